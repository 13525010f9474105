"""The one YAML reader and writer of the SIL tooling: PyYAML's safe loader, floats as in YAML 1.2.

PyYAML resolves plain scalars by YAML 1.1, where a float needs a dot and a signed exponent:
``1e6``, ``2.5e3``, ``1E-3`` and ``-.5`` are strings there, so ``duration: 1e6`` would be
refused as "expected a number". :class:`Loader` is PyYAML's SafeLoader with the float
resolver of YAML 1.2 (core schema): ``1e6``, ``-2.5E-3``, ``.5``, ``1.``, ``.inf``, ``-.Inf``
and ``.nan`` are floats; integers (``10``, ``-3``), booleans, null and everything else
resolve as before. :class:`Dumper` writes with the same resolver, so a string that reads as
a float here (``'1e6'``) is quoted and comes back a string.

Every YAML file the SIL tooling reads (scenarios, campaign specs, emulator ``--set`` values,
bag metadata, the scenario stored in a bag) goes through :func:`load`; what it writes for
itself to read again, through :func:`dump`.
"""

import re

import yaml

YAMLError = yaml.YAMLError

_FLOAT_TAG = 'tag:yaml.org,2002:float'
# YAML 1.2 core schema floats (a dot or an exponent is required: '10' stays an integer),
# plus YAML 1.1's '_' digit separators and base-60 floats that PyYAML accepted before.
_FLOAT = re.compile(r'''^(?:
    [-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
  | [-+]?(?:[0-9][0-9_]*)[eE][-+]?[0-9]+
  | [-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
  | [-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*
  | [-+]?\.(?:inf|Inf|INF)
  | \.(?:nan|NaN|NAN))$''', re.X)


def _use_yaml12_floats(cls) -> None:
    """Give cls (a Loader or Dumper class) its own resolvers, with the YAML 1.2 float one."""
    resolvers = {}
    for first, entries in cls.yaml_implicit_resolvers.items():
        resolvers[first] = [(tag, _FLOAT if tag == _FLOAT_TAG else regexp)
                            for tag, regexp in entries]
    for first in '-+0123456789.':
        if all(tag != _FLOAT_TAG for tag, _ in resolvers.setdefault(first, [])):
            resolvers[first].insert(0, (_FLOAT_TAG, _FLOAT))
    cls.yaml_implicit_resolvers = resolvers


class Loader(yaml.SafeLoader):
    """PyYAML's SafeLoader, reading floats as YAML 1.2 does (``1e6`` is a number).

    A key given twice in one mapping is an error (YAML requires keys to be unique; PyYAML
    would keep the last value silently).
    """

    def construct_mapping(self, node, deep=False):
        """Build a mapping; refuse a key that appears twice in it."""
        seen = set()
        for key_node, _ in node.value:
            if isinstance(key_node, yaml.ScalarNode):
                key = self.construct_scalar(key_node)
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f'the key {key!r} is given twice', key_node.start_mark)
                seen.add(key)
        return super().construct_mapping(node, deep)


class Dumper(yaml.SafeDumper):
    """PyYAML's SafeDumper with the resolver of :class:`Loader` (quotes ``'1e6'``)."""


_use_yaml12_floats(Loader)
_use_yaml12_floats(Dumper)


def load(text):
    """Return the data of one YAML document (str or bytes), read with :class:`Loader`.

    :raises yaml.YAMLError: for text that is not valid YAML
    """
    return yaml.load(text, Loader=Loader)  # noqa: S506 - Loader is a SafeLoader


def dump(data, **kwargs) -> str:
    """Return data as YAML text that :func:`load` reads back unchanged (sort_keys etc. pass)."""
    return yaml.dump(data, Dumper=Dumper, **kwargs)
