"""Tracking controller of the underactuated ship: backstepping law, pairing core, node."""
