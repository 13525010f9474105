#!/usr/bin/env python3
"""Replay a bag over ROS 2 with /clock from its time: python scripts/play_bag.py BAG [options].

Options: --rate R, --start-offset S, --topics T [T ...], --loop, --no-clock,
--wait-for-subscribers N; --help lists them. Ctrl-C stops cleanly (exit 130). Runs in the
project's ROS domain isolation like every script: set ROS_DOMAIN_ID to reach your own nodes.
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402

if __name__ == '__main__':
    _env.ensure()
    from ship_sil.bags.player import main  # noqa: E402  (importable only inside the environment)
    sys.exit(main())
