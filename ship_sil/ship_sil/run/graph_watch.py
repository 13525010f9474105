"""The graph probe of a run with a foreign controller: its process and its newest snapshot.

run_sil.py starts :mod:`ship_sil.tools.graph_probe` in the run's ROS domain next to the
nodes; :class:`GraphWatch` keeps the probe's newest snapshot, which
:func:`ship_sil.run.controller_check.diagnose` reads while the run waits for its controller
and when its start-up fails.
"""

import json
import subprocess
import sys
import threading

from ship_sil.run.controller_check import diagnose, found_controller


class GraphWatch:
    """A graph probe process and the newest snapshot it printed."""

    def __init__(self, env: dict, namespace: str, period: float = 1.0):
        self.namespace = namespace
        self.latest = None
        self.seen = None  # the newest snapshot that shows the controller's endpoints
        self.proc = subprocess.Popen(
            [sys.executable, '-m', 'ship_sil.tools.graph_probe', '--period', f'{period:g}'],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            try:
                self.latest = json.loads(line)
            except ValueError:
                continue
            if found_controller(self.latest, self.namespace):
                self.seen = self.latest

    def problems(self) -> list:
        """Return what the newest snapshot shows wrong with the controller ([]: none yet)."""
        return diagnose(self.latest, self.namespace) if self.latest is not None else []

    def contract_problems(self) -> list:
        """Return what the last snapshot with the controller in it shows wrong ([]: nothing).

        What a run that went to its end still had wrong (a shallow history, a BEST_EFFORT
        subscription) breaks the contract although the run finished.
        """
        return diagnose(self.seen, self.namespace) if self.seen is not None else []

    def stop(self) -> None:
        """Stop the probe."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
