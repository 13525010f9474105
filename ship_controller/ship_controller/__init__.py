"""Tracking controller of the underactuated ship: the backstepping law and its node."""
