#!/usr/bin/env python3
"""Recover a damaged bag (e.g. its recorder was killed): salvage every complete chunk.

--help lists the options; see ship_sil/ship_sil/bags/recovery.py.
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402

if __name__ == '__main__':
    _env.ensure()
    from ship_sil.bags.recovery import main  # noqa: E402
    sys.exit(main(sys.argv[1:]))
