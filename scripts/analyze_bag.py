#!/usr/bin/env python3
"""Analyse a bag of run_sil.py: metrics.json and the paper's figures; compare two runs.

--help lists the options; see ship_sil/ship_sil/analysis/cli.py.
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402

if __name__ == '__main__':
    _env.ensure()
    from ship_sil.analysis.cli import main  # noqa: E402
    sys.exit(main(sys.argv[1:]))
