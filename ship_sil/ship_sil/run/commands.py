"""Command lines that stand in for a node of a run: ``--plant CMD`` and ``--controller CMD``.

A vessel driver started as the plant (docs/vessel_interface.md) or a controller of another
project (docs/controller_interface.md) is given as one shell-like string whose placeholders
are filled for the run: :data:`PLACEHOLDERS` names them. run_sil.py fills them when it starts
the run, resim_controller.py again when it re-runs a bag's controller.
"""

from pathlib import Path
import shlex
import shutil
import sys

#: The placeholders of a command: (what kind of text it becomes, what it is).
PLACEHOLDERS = {
    'python': ('a path', 'the Python interpreter of the run'),
    'namespace': ('a word', 'the ROS namespace of the run, e.g. /ship'),
    'scenario': ('a path', 'of a YAML file holding the resolved scenario'),
    'control_rate': ('a number', 'the control rate [Hz]'),
    'duration': ('a number', 'the duration of the run [s]'),
    'use_sim_time': ('a word', 'true when the run has a simulated plant (it owns /clock), '
                     'else false'),
    'datum_lat': ('a number', "latitude of the odom frame's origin [deg]: a route's "
                  'datum_lat, else the default datum (ship_core.geodesy)'),
    'datum_lon': ('a number', "longitude of the odom frame's origin [deg], likewise"),
    'mode': ('a word', 'the time base: lockstep, realtime (a simulated plant owns /clock) or '
             'external (a vessel on the wall clock)'),
    'odom_subscribers': ('a number', "subscriptions of odom the run's nodes make (a plant "
                         'waits for them before sample 0: docs/plant_interface.md)'),
    'clock_subscribers': ('a number', "subscriptions of /clock the run's nodes make, "
                          'likewise'),
}


def placeholder_help() -> str:
    """Return the placeholders as help text: {name} (kind: what), one after the other."""
    return '; '.join(f'{{{name}}} ({kind}: {what})'
                     for name, (kind, what) in PLACEHOLDERS.items())


def datum_of(scenario) -> tuple:
    """Return the (lat, lon) [deg] of the odom frame's origin that the scenario's path uses."""
    from ship_core.geodesy import DEFAULT_DATUM
    path = scenario.path
    if hasattr(path, 'datum_lat'):  # a route, local or geodetic: its odom frame's origin
        return path.datum_lat, path.datum_lon
    return DEFAULT_DATUM


class CommandError(ValueError):
    """A command line that cannot be used; the message names the option and the fix."""


def placeholder_values(namespace: str, scenario, scenario_file: Path, mode: str,
                       readers: dict = None) -> dict:
    """Return {placeholder: text} for a run of scenario in mode (lockstep, realtime, external).

    readers: {'odom': n, 'clock': n} subscriptions of the run's nodes
    (ship_sil.run.launch.plant_readers); 1 each when not given.
    """
    readers = readers or {'odom': 1, 'clock': 1}
    return {'python': sys.executable, 'namespace': namespace, 'scenario': str(scenario_file),
            'control_rate': f'{scenario.control_rate:g}', 'duration': f'{scenario.duration:g}',
            'use_sim_time': 'false' if mode == 'external' else 'true', 'mode': mode,
            'odom_subscribers': str(readers['odom']), 'clock_subscribers': str(readers['clock']),
            **dict(zip(('datum_lat', 'datum_lon'), (f'{v!r}' for v in datum_of(scenario))))}


def fill(option: str, text: str, values: dict, other: str) -> list:
    """Return the argv of the command text with its placeholders filled.

    other: what the option takes besides a command, for the message ('sim, external').

    :raises CommandError: the text does not split, names an unknown placeholder, or its
        program is not an executable on the PATH
    """
    try:
        argv = [part.format(**values) for part in shlex.split(text)]
    except (ValueError, KeyError, IndexError) as exc:
        raise CommandError(f'{option}: cannot use {text!r} as a command ({exc}); known '
                           f'placeholders: {", ".join("{" + k + "}" for k in values)}') from None
    if not argv or shutil.which(argv[0]) is None:
        raise CommandError(f'{option}: {argv[0] if argv else "(empty)"!r} is neither {other} '
                           f'nor an executable command')
    return argv
