"""Option types and the one-line error of the command-line scripts (standard library only).

Each script's parser exits 2 with one line, ``<prog>: <what is wrong>``, for a bad option;
the types below name what they expected.
"""

import argparse
import sys


def parser(prog: str, description: str) -> argparse.ArgumentParser:
    """Return an ArgumentParser whose errors are one line on stderr and exit 2."""
    class _Parser(argparse.ArgumentParser):
        def error(self, message):
            print(f'{prog}: {message}', file=sys.stderr)
            sys.exit(2)
    return _Parser(prog=prog, description=description)


def add_odometry_noise(p: argparse.ArgumentParser, note: str = '') -> None:
    """Add --position-noise, --heading-noise and --velocity-noise (note: before each help)."""
    p.add_argument('--position-noise', type=non_negative, default=0.0, metavar='M',
                   help=f'{note}standard deviation of the odometry position noise [m]')
    p.add_argument('--heading-noise', type=non_negative, default=0.0, metavar='DEG',
                   help=f'{note}standard deviation of the heading noise [deg]')
    p.add_argument('--velocity-noise', type=non_negative, default=0.0, metavar='M/S',
                   help=f'{note}standard deviation of the velocity noise [m/s] (the yaw rate: '
                        f'this in rad/s over the length)')


def current(text: str) -> tuple:
    """Return (speed [m/s], direction [deg]) of 'SPEED,DIRECTION'."""
    try:
        speed, direction = (float(a) for a in text.split(','))
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected SPEED,DIRECTION (m/s, deg), got '
                                         f'{text!r}') from None
    if not (0.0 <= speed <= 10.0) or direction != direction:
        raise argparse.ArgumentTypeError(f'the speed must be 0 to 10 m/s, got {text!r}')
    return speed, direction


def non_negative(text: str) -> float:
    """Return a finite number >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
    if not value >= 0.0 or value == float('inf'):
        raise argparse.ArgumentTypeError(f'expected a finite number >= 0, got {text!r}')
    return value


def positive(text: str) -> float:
    """Return a finite number > 0."""
    value = non_negative(text)
    if value == 0.0:
        raise argparse.ArgumentTypeError(f'expected a number > 0, got {text!r}')
    return value


def add_fit_filter(p: argparse.ArgumentParser) -> None:
    """Add the regression's velocities, filter and span (identify_model.py, identify_vessel.py)."""
    p.add_argument('--velocities', choices=('odometry', 'pose'), default='odometry',
                   help="where the fit's velocities come from: the odometry's twist (default; "
                        'a GNSS velocity and a yaw rate) or the pose differentiated (for '
                        'odometry without velocities)')
    p.add_argument('--window', type=positive, default=1.0, metavar='S',
                   help='the Savitzky-Golay filter length [s] (default 1)')
    p.add_argument('--span', type=non_negative, default=2.0, metavar='S',
                   help='the integral of the equations [s] (default 2; 0: the equations at the '
                        'samples, with the filtered rates)')
