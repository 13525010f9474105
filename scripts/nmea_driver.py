#!/usr/bin/env python3
"""Run the NMEA 0183 vessel driver node: python scripts/nmea_driver.py [--ros-args ...].

The same node as `ros2 run ship_vessel_driver nmea_driver`; see
ship_vessel_driver/ship_vessel_driver/nmea_driver_node.py for its parameters, and
docs/vessel_interface.md for how it fits the SIL.
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402

if __name__ == '__main__':
    _env.ensure()
    from ship_vessel_driver.nmea_driver_node import main  # noqa: E402
    sys.exit(main(sys.argv))
