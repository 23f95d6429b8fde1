"""Argument checks shared by the builders and the command-line drivers.

Every check raises ValueError (TypeError for a wrong kind of object) with a message that names the
parameter, the value given and the valid range, before anything is added to the scene.
"""
import math
import numbers


def _describe(value):
    return repr(value)


def real(name, value, lo=None, hi=None, lo_open=False, hi_open=False):
    """A finite real number within the given bounds; returns it as float."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError("%s = %s: expected a number" % (name, _describe(value)))
    v = float(value)
    lo_ok = lo is None or (v > lo if lo_open else v >= lo)
    hi_ok = hi is None or (v < hi if hi_open else v <= hi)
    if not math.isfinite(v) or not lo_ok or not hi_ok:
        rng = "%s%s, %s%s" % ("(" if lo_open or lo is None else "[", "-inf" if lo is None else "%g" % lo,
                              "inf" if hi is None else "%g" % hi, ")" if hi_open or hi is None else "]")
        raise ValueError("%s = %s is invalid: must be a finite number in %s" % (name, _describe(value), rng))
    return v


def positive(name, value):
    return real(name, value, lo=0, lo_open=True)


def non_negative(name, value):
    return real(name, value, lo=0)


def boolean(name, value):
    """True or False (not 0, 1 or a string); returns it."""
    if not isinstance(value, bool):
        raise TypeError("%s = %s: expected True or False" % (name, _describe(value)))
    return value


def integer(name, value, lo=None, hi=None):
    """An integer (bool excluded) within [lo, hi]; returns it as int."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError("%s = %s: expected an integer" % (name, _describe(value)))
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ValueError("%s = %s is invalid: must be an integer in [%s, %s]"
                         % (name, v, "-inf" if lo is None else lo, "inf" if hi is None else hi))
    return v


def vector3(name, value):
    """Three finite numbers; returns a tuple of floats."""
    try:
        items = list(value)
    except TypeError:
        raise TypeError("%s = %s: expected three numbers" % (name, _describe(value)))
    if len(items) != 3:
        raise ValueError("%s = %s is invalid: expected three numbers, got %d" % (name, _describe(value), len(items)))
    return tuple(real("%s[%d]" % (name, k), x) for k, x in enumerate(items))


def points(name, value, min_count=1):
    """A sequence of 3D points with finite coordinates; returns a list of float tuples."""
    try:
        items = list(value)
    except TypeError:
        raise TypeError("%s: expected a list of points (x, y, z)" % name)
    if len(items) < min_count:
        raise ValueError("%s is invalid: needs at least %d points, got %d" % (name, min_count, len(items)))
    return [vector3("%s[%d]" % (name, i), p) for i, p in enumerate(items)]
