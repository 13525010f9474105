"""A simulated vessel behind NMEA 0183 (the emulator that the vessel driver is tested with)."""
