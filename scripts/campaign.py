#!/usr/bin/env python3
"""Run a campaign of SIL runs: python scripts/campaign.py SPEC [--cluster ADDRESS|local] ...

--help lists the options; docs/campaigns.md describes the spec and the results.
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402

if __name__ == '__main__':
    _env.ensure()
    from ship_sil.campaign.cli import main  # noqa: E402
    sys.exit(main(sys.argv[1:]))
