#!/usr/bin/env python3
"""Re-simulate the controller on a bag: python scripts/resim_controller.py BAG [--set K=V].

Feeds the recorded odometry and reference through the current controller node (over ROS)
and compares its commands and diagnostics with the recorded ones: identical for an
unchanged controller, a per-topic difference report otherwise. --fail-on-difference makes a
difference exit 1 (for regression checks); --json FILE writes the report.
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402

if __name__ == '__main__':
    _env.ensure()
    from ship_sil.tools.resim import main  # noqa: E402  (importable only inside the environment)
    sys.exit(main())
