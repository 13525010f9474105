"""Campaigns: many seeded runs from one spec, on a local pool or a Dask cluster."""
