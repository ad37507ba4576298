"""Units: every physical quantity in config may carry units ("25 ft", "19 ft 4 in", "65 kip")
or be a plain SI number. pint does the conversion; only the compound "19 ft 4 in" form is
parsed here, because pint would read it as a product (an area)."""
import re

import pint

from .errors import InputError

ureg = pint.UnitRegistry()
ureg.define("lbm = pound")

# The dimension each kind of quantity must have, and its SI unit.
DIMENSIONS = {
    "length": "m",
    "area": "m**2",
    "second_moment": "m**4",
    "section_modulus": "m**3",
    "mass": "kg",
    "mass_per_length": "kg/m",
    "density": "kg/m**3",
    "force": "N",
    "stiffness": "N/m",
    "damping": "N*s/m",
    "modulus": "Pa",
    "bending_stiffness": "N*m**2",
    "inertia": "kg*m**2",
    "speed": "m/s",
    "time": "s",
    "frequency": "Hz",
    "angle": "rad",
    "stress": "Pa",
    "moment": "N*m",
    "dimensionless": "",
}

_PAIR = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z_\"'][A-Za-z_0-9*/^\s\"'.]*?)\s*(?=$|[-+]?\d)")


def _parse(text):
    """Parse one quantity string; "19 ft 4 in" is the sum of its (number, unit) pairs."""
    text = text.strip().replace("^", "**")
    pairs = _PAIR.findall(text)
    if len(pairs) > 1 and "".join(n + u for n, u in pairs).replace(" ", "") == text.replace(" ", ""):
        total = None
        for number, unit in pairs:
            q = ureg.Quantity(float(number), unit.strip())
            total = q if total is None else total + q
        return total
    return ureg.Quantity(text)


def quantity(value, dimension, where=(None, None), positive=False, nonnegative=False):
    """Return ``value`` in SI units of ``dimension`` as a float.

    ``where`` is ``(file, key)`` for the error message. Plain numbers are taken as SI.
    """
    file, key = where
    si = DIMENSIONS[dimension]
    if isinstance(value, bool) or value is None:
        raise InputError(file, key, f"expected a {dimension}, got {value!r}")
    if isinstance(value, (int, float)):
        number = float(value)
    elif isinstance(value, str):
        try:
            q = _parse(value)
        except pint.UndefinedUnitError as e:
            unknown = ", ".join(repr(u) for u in e.unit_names)
            raise InputError(file, key, f"cannot read {value!r} as a {dimension}: {unknown} is not a known unit") from None
        except Exception:
            raise InputError(file, key, f"cannot read {value!r} as a {dimension}") from None
        # pint reads "25" as a Quantity with no units at all, so test for that rather than the type.
        if not isinstance(q, ureg.Quantity) or not q._units:
            number = float(q.magnitude if isinstance(q, ureg.Quantity) else q)
            if si:
                raise InputError(file, key, f"{value!r} has no unit; write a {dimension} with its unit, such as '1 {si}' (a bare number is SI only when unquoted in YAML)")
        else:
            try:
                number = float(q.to(si).magnitude) if si else float(q.to("dimensionless").magnitude)
            except pint.DimensionalityError:
                raise InputError(file, key, f"{value!r} is not a {dimension} (it has units of {q.units:~}; expected {si or 'none'})") from None
    else:
        raise InputError(file, key, f"expected a {dimension}, got {type(value).__name__} {value!r}")
    if number != number or number in (float("inf"), float("-inf")):
        raise InputError(file, key, f"{value!r} is not a finite number")
    if positive and not number > 0:
        raise InputError(file, key, f"must be greater than zero, got {value!r}")
    if nonnegative and number < 0:
        raise InputError(file, key, f"must not be negative, got {value!r}")
    return number


def to_unit(values, si_dimension, unit):
    """Convert SI values (array or float) of a dimension to the user's chosen ``unit``."""
    factor = ureg.Quantity(1.0, DIMENSIONS[si_dimension]).to(unit).magnitude
    return values * factor


def check_unit(unit, dimension, where=(None, None)):
    """Check that a report unit (e.g. 'psi') measures ``dimension``; return it."""
    try:
        ureg.Quantity(1.0, DIMENSIONS[dimension]).to(unit)
    except Exception:
        raise InputError(where[0], where[1], f"{unit!r} is not a unit of {dimension}") from None
    return unit
