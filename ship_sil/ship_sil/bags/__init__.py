"""Bags: writing, reading and recovering MCAP files, the recorder node and the player."""
