"""The key-by-key reader of one YAML mapping (a scenario, bridge or train file's section).

``Section`` takes the values of a mapping one key at a time, with units and ranges (units.quantity),
and reports leftovers: every problem is an :class:`InputError` naming the file and the key path.
It is a primitive: the config package reads files with it, and each physics module that owns a
section of a file (a vehicle model, the track irregularity) parses its own keys with it.
"""
from .errors import InputError
from .units import plausible, quantity, show

MAX_NAME = 200                # characters of a name (it labels tables and plots)
MAX_ID = 80                   # characters of a joint or member id


class Section:
    """One mapping of a YAML file, read key by key so that leftovers can be reported. With
    ``extreme`` (solver.allow_extreme), values outside their plausible range are only warned about."""

    def __init__(self, data, file, path="", extreme=False):
        if not isinstance(data, dict):
            raise InputError(file, path, f"expected a mapping, got {type(data).__name__}")
        self.data, self.file, self.path, self.used, self.extreme = data, file, path, set(), extreme

    def key(self, name):
        return f"{self.path}.{name}" if self.path else name

    def where(self, name):
        return (self.file, self.key(name))

    def has(self, name):
        return name in self.data

    def child(self, value, name):
        """The mapping ``value`` found under key ``name`` (a key path relative to this section)."""
        return Section(value, self.file, self.key(name), self.extreme)

    def raw(self, name, default=KeyError):
        self.used.add(name)
        if name not in self.data:
            if default is KeyError:
                raise InputError(self.file, self.key(name), "missing key")
            return default
        return self.data[name]

    def quantity(self, value, dimension, key, within=None, **sign):
        return quantity(value, dimension, (self.file, key), within=within, extreme=self.extreme, **sign)

    def q(self, name, dimension, default=KeyError, positive=False, nonnegative=False, within=None):
        value = self.raw(name, default)
        if value is default and default is not KeyError:
            return default
        return self.quantity(value, dimension, self.key(name), within, positive=positive, nonnegative=nonnegative)

    def qlist(self, name, dimension, default=KeyError, positive=False, nonnegative=False):
        value = self.raw(name, default)
        if value is default and default is not KeyError:
            return default
        if not isinstance(value, list) or not value:
            raise InputError(self.file, self.key(name), f"expected a non-empty list of {dimension} values")
        return [self.quantity(v, dimension, f"{self.key(name)}[{i}]", positive=positive, nonnegative=nonnegative)
                for i, v in enumerate(value)]

    def plausible(self, number, dimension, name, within):
        return plausible(number, dimension, self.where(name), None, within, self.extreme)

    def choice(self, name, options, default=KeyError):
        value = self.raw(name, default)
        if isinstance(value, (list, dict)) or value not in options:
            raise InputError(self.file, self.key(name), f"must be one of {', '.join(map(str, options))}; got {show(value)}")
        return value

    def text(self, name, default=KeyError):
        value = self.raw(name, default)
        if value is None or isinstance(value, (dict, list)):
            raise InputError(self.file, self.key(name), f"expected a name, got {show(value)}")
        value = str(value)
        if len(value) > MAX_NAME:
            raise InputError(self.file, self.key(name), f"a name of {len(value)} characters is longer than the limit of {MAX_NAME}: {show(value)}")
        return value

    def number(self, name, default=KeyError, positive=False, integer=False, maximum=None):
        """A plain number; ``maximum`` is a hard cap (a size the program cannot hold)."""
        if default is None and name not in self.data:
            self.used.add(name)
            return None
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(self.file, self.key(name), f"expected a number, got {show(value)}")
        if not abs(float(value)) < float("inf"):
            raise InputError(self.file, self.key(name), f"{show(value)} is not a finite number")
        if integer and not float(value).is_integer():
            raise InputError(self.file, self.key(name), f"expected a whole number, got {show(value)}")
        if positive and value <= 0:
            raise InputError(self.file, self.key(name), f"must be greater than zero, got {show(value)}")
        if maximum is not None and value > maximum:
            raise InputError(self.file, self.key(name), f"{show(value)} is above the limit of {maximum}")
        return int(value) if integer else value

    def flag(self, name, default=KeyError):
        value = self.raw(name, default)
        if not isinstance(value, bool):
            raise InputError(self.file, self.key(name), f"expected true or false, got {show(value)}")
        return value

    def ids(self, name, default=KeyError):
        value = self.raw(name, default)
        if not isinstance(value, list):
            raise InputError(self.file, self.key(name), f"expected a list of ids, got {show(value)}")
        return [_id(v, self.file, f"{self.key(name)}[{i}]") for i, v in enumerate(value)]

    def sub(self, name, default=KeyError):
        value = self.raw(name, default)
        if value is default and default is not KeyError:
            value = {}
        return self.child(value, name)

    def items(self, name, default=KeyError):
        value = self.raw(name, default)
        if value is default and default is not KeyError:
            return []
        if not isinstance(value, list):
            raise InputError(self.file, self.key(name), "expected a list")
        return [self.child(v, f"{name}[{i}]") for i, v in enumerate(value)]

    def done(self):
        unknown = [k for k in self.data if k not in self.used]
        if unknown:
            raise InputError(self.file, self.key(unknown[0]), f"unknown key (known here: {', '.join(sorted(self.used)) or 'none'})")


def _id(value, file, key):
    if isinstance(value, bool) or value is None or isinstance(value, (list, dict)):
        raise InputError(file, key, f"expected a joint or member id, got {show(value)}")
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        value = int(value)
    value = str(value)
    if len(value) > MAX_ID:
        raise InputError(file, key, f"an id of {len(value)} characters is longer than the limit of {MAX_ID}: {show(value)}")
    return value
