"""Wall-clock timing samples for reports (latency, period jitter); never used for control."""

import json


class Timing:
    """Wall-clock samples for reports (latency, period jitter); never used for control."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.samples = []

    def add(self, seconds: float) -> None:
        """Record one sample (if enabled)."""
        if self.enabled:
            self.samples.append(seconds)

    def report(self, node, what: str) -> None:
        """Log 'timing <what> {n, p50_us, p99_us, max_us}' as one JSON line."""
        if not self.enabled or not self.samples:
            return
        s = sorted(self.samples)

        def pct(q):
            return round(s[min(len(s) - 1, int(q * len(s)))] * 1e6, 1)

        node.get_logger().info(f'timing {what} ' + json.dumps(
            {'n': len(s), 'p50_us': pct(0.5), 'p99_us': pct(0.99), 'max_us': pct(1.0)}))
