"""The graph probe of a run with a foreign controller or plant: its process and snapshots.

run_sil.py starts :mod:`ship_sil.tools.graph_probe` in the run's ROS domain next to the
nodes; :class:`GraphWatch` keeps the probe's newest snapshot, which
:func:`ship_sil.run.controller_check.diagnose` (a controller of another project) and
:func:`ship_sil.run.plant_check.diagnose_graph` (a plant of another project) read while the
run waits for its first sample and when its start-up fails.
"""

import json
import subprocess
import sys
import threading

from ship_sil.run.controller_check import diagnose, found_controller, STALL_HINT
from ship_sil.run.plant_check import diagnose_graph


class GraphWatch:
    """A graph probe process and the newest snapshot it printed."""

    def __init__(self, env: dict, namespace: str, period: float = 1.0):
        self.namespace = namespace
        self.latest = None
        self.seen = None  # the newest snapshot that shows the controller's endpoints
        self._said = (None, [])  # (snapshot, its diagnosis): each snapshot diagnosed once
        self._frozen = False  # no snapshot taken from here on (the run's nodes are stopping)
        self.proc = subprocess.Popen(
            [sys.executable, '-m', 'ship_sil.tools.graph_probe', '--period', f'{period:g}'],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            if self._frozen:
                continue
            try:
                self.latest = json.loads(line)
            except ValueError:
                continue
            if found_controller(self.latest, self.namespace):
                self.seen = self.latest

    def problems(self) -> list:
        """Return what the newest snapshot shows wrong with the controller ([]: none yet)."""
        latest = self.latest
        if latest is None:
            return []
        if self._said[0] is not latest:
            self._said = (latest, diagnose(latest, self.namespace))
        return self._said[1]

    def plant_problems(self) -> list:
        """Return what the newest snapshot shows wrong with a foreign plant ([]: none yet)."""
        return diagnose_graph(self.latest, self.namespace)

    def contract_problems(self) -> list:
        """Return what the last snapshot with the controller in it shows wrong ([]: nothing).

        What a run that went to its end still had wrong (a shallow history, a BEST_EFFORT
        subscription) breaks the contract although the run finished; its parameter services
        are not judged then (the run started, so they answered or were not needed, and a
        snapshot may list a node's endpoints before its services).
        """
        if self.seen is None:
            return []
        return diagnose(self.seen, self.namespace, services=False)

    def failure_problems(self, failure: str, started: bool) -> list:
        """Return what to say of the controller when the run failed with the line failure.

        Nothing when the controller itself exited (its own line says why). Before the first
        sample: what the newest snapshot shows; after it: what the last snapshot with the
        controller showed, else, when it matched everything and stopped answering, what the
        graph cannot show (STALL_HINT).
        """
        if failure.startswith('controller (pid'):
            return []
        if not started:
            return self.problems()
        problems = self.contract_problems()
        if not problems and 'stopped answering' in failure:
            problems = [STALL_HINT]
        return problems

    def freeze(self) -> None:
        """Keep the snapshots as they are from now on.

        What the run's nodes show while they stop is no fault of theirs (a stopping
        controller's endpoints go one by one).
        """
        self._frozen = True

    def stop(self) -> None:
        """Stop the probe."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
