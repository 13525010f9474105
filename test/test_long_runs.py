"""Long in-process runs: progress while stepping (the supervisor's stall window), flat memory.

run_sil.py stops a recorded run whose progress time has not changed for 30 s as stalled, so
an in-process run must report progress during its stepping, whatever its length and its
executor, and must not grow with its length. Real run_sil.py runs over real DDS; stdout is
a pipe, so run_sil prints a progress line every 5 s of wall time.
"""

from pathlib import Path
import re
import subprocess
import sys
import threading
import time

from conftest import ROOT
import pytest
from sil_helpers import children
import yaml

pytestmark = pytest.mark.ros
PROGRESS = re.compile(r'^\[[#.]+\]\s+([0-9.]+)/')
STEPPING = re.compile(r'stepping took ([0-9.]+) s')


def rss_mb(pid: int) -> float:
    """Return the resident set size of process pid [MB], or nan once it has gone."""
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float('nan')


def run_watched(args, on_progress=None, timeout: float = 400.0):
    """Run run_sil.py with args; return (exit code, stdout lines, [(wall time, t)]).

    on_progress(proc, t) is called at each progress line, as it arrives.
    """
    proc = subprocess.Popen([sys.executable, 'scripts/run_sil.py', *map(str, args)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            bufsize=1)
    killer = threading.Timer(timeout, proc.kill)
    killer.start()
    lines, seen = [], []
    try:
        for line in proc.stdout:
            lines.append(line.rstrip('\n'))
            m = PROGRESS.match(line)
            if m:
                seen.append((time.monotonic(), float(m.group(1))))
                if on_progress is not None:
                    on_progress(proc, seen[-1][1])
        code = proc.wait()
    finally:
        killer.cancel()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return code, lines, seen


def test_an_in_process_run_reports_progress_while_it_steps(tmp_path):
    # 60,000 steps: 7-18 s of stepping on a shared 2-core machine, so several 5-s progress
    # lines fall within it; each must show a later time than the one before. Before the fix
    # the EventsExecutor's loop never came back to the progress while callbacks kept coming,
    # every line said 0.0 until the end, and the supervisor stopped the run (after 30 s
    # without progress).
    duration, bag = 1200, tmp_path / 'long'
    code, lines, seen = run_watched(['--in-process', '--duration', duration, '--out', bag])
    out = '\n'.join(lines[-40:])
    assert code == 0, out
    stepping = float(STEPPING.search(out).group(1))
    during = [t for _, t in seen if 0.0 < t < duration]
    assert len(during) >= max(1, int(stepping / 5.0) - 1), (stepping, seen)
    assert all(a < b for a, b in zip(during, during[1:])), seen
    # ... and the bag is complete: every topic has one message per step.
    steps = duration * 50
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in info['topics_with_message_count']}
    status = counts.pop('/ship/plant/status')  # one a second of sim time, and the last
    visual = {t: counts.pop(t) for t in ('/ship/reference_path', '/ship/travelled_path',
                                         '/ship/markers')}
    assert len(counts) == 5 and set(counts.values()) == {steps}, counts
    assert status == duration + 1
    assert visual == {'/ship/reference_path': 1, '/ship/travelled_path': duration // 2,
                      '/ship/markers': duration * 5}
    assert out.count(f'{steps} messages recorded, {steps} published') == 5, out


def test_an_in_process_run_with_the_single_executor_does_not_grow(tmp_path):
    # RSS of the in-process node process, sampled at each progress line, against the steps
    # done. Before the fix SingleThreadedExecutor added a done callback to one future for every
    # callback of the run (about 10 per step with the recorder): 2,300 kB per 1000 steps. Now
    # the process grows by 7-21 kB per 1000 steps (the bag's chunk index). The bound sits
    # between the two, 7 times above the one and 15 times below the other.
    samples = []

    def sample(proc, t):
        pids = [p for p, cmd in children(proc.pid).items() if 'ship_sil.run.inprocess' in cmd]
        if t > 0.0 and len(pids) == 1:
            samples.append((t * 50, rss_mb(pids[0])))

    duration = 400  # progress comes every 5 s: enough samples however fast the machine
    code, lines, seen = run_watched(['--in-process', '--executor', 'single', '--duration',
                                     duration, '--out', tmp_path / 'single'], sample)
    assert code == 0, '\n'.join(lines[-40:])
    samples = [(k, mb) for k, mb in samples if k < duration * 50 and mb == mb]
    assert len(samples) >= 3, (samples, seen)  # the first is left out: warm-up
    (k0, mb0), (k1, mb1) = samples[1], samples[-1]
    assert k1 - k0 >= 5000, samples
    per_kstep = (mb1 - mb0) * 1024.0 / ((k1 - k0) / 1000.0)  # kB per 1000 steps
    assert per_kstep < 150.0, (per_kstep, samples)
