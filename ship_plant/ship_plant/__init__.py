"""Simulated underactuated ship: model (eq. (4) of the paper), disturbances, integrator."""
