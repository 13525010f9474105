#!/usr/bin/env python3
"""Run the vessel emulator (a ship behind NMEA 0183 over UDP): python scripts/vessel_emulator.py.

--help lists the options; see ship_sil/ship_sil/vessel/emulator.py.
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402

if __name__ == '__main__':
    _env.ensure()
    from ship_sil.vessel.emulator import main  # noqa: E402
    sys.exit(main(sys.argv[1:]))
