#!/usr/bin/env python3
"""Run the ship SIL: python scripts/run_sil.py [options]; --help lists them.

The first run sets up the project-local environment (see scripts/_env.py), later runs reuse it.
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402

if __name__ == '__main__':
    _env.ensure()
    from ship_sil.run.cli import main  # noqa: E402  (importable only inside the environment)
    sys.exit(main(sys.argv[1:]))
