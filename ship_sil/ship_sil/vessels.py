"""The vessel library: vessels/<name>.yaml files, each a :class:`ship_core.vessel.Vessel`.

A scenario names one with ``vessel: NAME`` (a file of the library) or ``vessel: FILE`` (a
path ending in .yaml or .yml, e.g. a copy edited for one's own boat).
"""

from pathlib import Path

from ship_controller.robust import RobustGains
from ship_core.config import ConfigError, from_dict
from ship_core.vessel import Vessel

#: The library's folder.
VESSEL_DIR = Path(__file__).resolve().parents[2] / 'vessels'


def library() -> list:
    """Return the names of the library's vessels, sorted."""
    return sorted(p.stem for p in VESSEL_DIR.glob('*.yaml'))


def library_names(text: str, where: str = '--vessels') -> list:
    """Return the vessels of a comma-separated list of library names (empty: all of them).

    :raises ConfigError: naming the first that is not a vessel of the library
    """
    names = [n.strip() for n in text.split(',') if n.strip()] or library()
    unknown = [n for n in names if n not in library()]
    if unknown:
        raise ConfigError(f'{where}: {unknown[0]!r} is not a vessel of the library (one of '
                          f'{", ".join(library())})')
    return names


def vessel_file(name: str, where: str = 'vessel') -> Path:
    """Return the file of a vessel named by library name or by path."""
    if not isinstance(name, str) or not name:
        raise ConfigError(f'{where}: expected a vessel name ({", ".join(library())}) or a '
                          f'.yaml file, got {name!r}')
    if name.endswith(('.yaml', '.yml')) or '/' in name:
        path = Path(name)
        if not path.is_file():
            raise ConfigError(f'{where}: no such vessel file {name!r}')
        return path
    path = VESSEL_DIR / f'{name}.yaml'
    if not path.is_file():
        raise ConfigError(f'{where}: {name!r} is not a vessel of the library (one of '
                          f'{", ".join(library())}) nor a .yaml file')
    return path


def load_vessel(name: str, where: str = 'vessel') -> Vessel:
    """Return the vessel of a library name or a file.

    :raises ConfigError: in one line naming the file and the key for any bad value
    """
    from ship_sil.scenario import load_yaml_file
    path = vessel_file(name, where)
    data = load_yaml_file(path, 'vessel file')
    try:
        vessel = from_dict(Vessel, data)
        from_dict(RobustGains, dict(vessel.robust_gains), 'robust_gains.')
    except ConfigError as exc:
        raise ConfigError(f'{where}: {path}: {exc}') from None
    return vessel
