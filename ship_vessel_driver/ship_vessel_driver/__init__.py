"""Vessel drivers behind the vessel interface (work in progress: the NMEA 0183 core)."""
