"""Metrics of a run computed from its bag alone (no ROS needed)."""

from pathlib import Path

import numpy as np

from ship_sil.bag import BagError, read_messages
from ship_sil.closed_loop import settling_time


def find_topic(topics, suffix: str) -> str:
    """Return the one topic of a bag whose name ends with suffix."""
    hits = [t for t in topics if t == suffix or t.endswith('/' + suffix.lstrip('/'))]
    if len(hits) != 1:
        raise BagError(f'the bag has {len(hits)} topics named *{suffix} '
                       f'(topics: {", ".join(sorted(topics)) or "none"})')
    return hits[0]


def diagnostics_arrays(bag: Path) -> dict:
    """Return t, x_e, y_e, psi_e, v4 arrays of a bag's controller diagnostics."""
    msgs = read_messages(bag)
    topic = find_topic(msgs, 'controller/diagnostics')
    rows = [(ts * 1e-9, m.x_e, m.y_e, m.psi_e, m.v4) for ts, m in msgs[topic]]
    if not rows:
        raise BagError(f'{bag}: {topic} has no messages')
    a = np.array(rows)
    return {'t': a[:, 0], 'x_e': a[:, 1], 'y_e': a[:, 2], 'psi_e': a[:, 3], 'v4': a[:, 4]}


def tracking_summary(bag: Path, position_threshold: float = 0.1,
                     heading_threshold: float = 0.05) -> dict:
    """Return settling times and final errors of a recorded run."""
    d = diagnostics_arrays(bag)
    pos = np.hypot(d['x_e'], d['y_e'])
    head = np.abs(d['psi_e'])
    return {
        'position_settling_s': settling_time(d['t'], pos, position_threshold),
        'heading_settling_s': settling_time(d['t'], head, heading_threshold),
        'final_position_error_m': float(pos[-1]),
        'final_heading_error_rad': float(head[-1]),
    }
