"""Argument checks shared by the public functions: each raises the library's typed errors, naming the argument."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assc_verify.errors import ArgumentTypeError, ComplexArrayError, OptionError, ShapeError


def require_type(name: str, value: Any, types: type | tuple[type, ...], expected: str | None = None) -> None:
    """Raise :class:`ArgumentTypeError` unless ``value`` is an instance of ``types``."""
    if not isinstance(value, types):
        if expected is None:
            ts = types if isinstance(types, tuple) else (types,)
            expected = " or ".join(t.__name__ for t in ts)
        raise ArgumentTypeError(name, value, expected)


def real_number(name: str, value: Any) -> float:
    """A finite real number (bools and strings are refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ArgumentTypeError(name, value, "a real number")
    v = float(value)
    if not math.isfinite(v):
        raise OptionError(name, value, "must be a finite number")
    return v


def positive_number(name: str, value: Any, unit: str = "") -> float:
    """A finite real number > 0."""
    v = real_number(name, value)
    if v <= 0:
        raise OptionError(name, value, f"must be > 0{' ' + unit if unit else ''}")
    return v


def integer(name: str, value: Any, minimum: int | None = None, maximum: int | None = None, why: str = "") -> int:
    """An integer (not a bool) within [minimum, maximum].

    A non-integral number is a bad value (:class:`OptionError`), a non-number a bad type.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer, float, np.floating)):
        raise ArgumentTypeError(name, value, "an integer")
    if not isinstance(value, (int, np.integer)):
        raise OptionError(name, value, "must be an integer")
    v = int(value)
    if minimum is not None and v < minimum:
        raise OptionError(name, value, f"must be at least {minimum}")
    if maximum is not None and v > maximum:
        from assc_verify.errors import ResourceError

        raise ResourceError(name, value, f"must be at most {maximum:,}{' (' + why + ')' if why else ''}")
    return v


def seed_list(value: Any, what: str = "disturbance", name: str = "seeds") -> tuple[int, ...]:
    """A non-empty sequence of seeds (integers >= 0) as a tuple; ``what`` names the kind in the messages."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise ArgumentTypeError(name, value, f"a sequence of {what} seeds")
    seeds = tuple(integer(name, s, 0) for s in value)
    if not seeds:
        raise OptionError(name, value, f"give at least one {what} seed (the claims compare means over them)")
    return seeds


def float_array(name: str, value: Any, expected: str = "an array of numbers") -> NDArray[np.float64]:
    """``value`` as a float array, or :class:`ArgumentTypeError` (text, None, ragged or non-numeric input) or
    :class:`ComplexArrayError` (complex input).

    A complex input is refused rather than cast: NumPy's cast would drop the imaginary part with a warning only.
    """
    if isinstance(value, (str, bytes)) or value is None:
        raise ArgumentTypeError(name, value, expected)
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):
        raise ArgumentTypeError(name, value, expected) from None
    if raw.dtype.kind == "c" or (raw.dtype.kind == "O" and any(isinstance(v, complex) for v in raw.ravel())):
        raise ComplexArrayError(name, value)
    try:
        return np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentTypeError(name, value, expected) from None


def finite_array(name: str, value: Any, last: int | None = None) -> NDArray[np.float64]:
    """A float array of finite numbers; with ``last`` its trailing dimension must be that size."""
    arr = float_array(name, value)
    if last is not None and (arr.ndim == 0 or arr.shape[-1] != last):
        raise ShapeError(name, arr.shape, f"(..., {last})")
    if not np.all(np.isfinite(arr)):
        raise OptionError(name, "non-finite entries", "must contain finite numbers only (no NaN or inf)")
    return arr


def as_samples(x: Any, name: str, width: int = 3) -> tuple[NDArray[np.float64], bool]:
    """Validate ``x`` as one vector (width,) or samples (N, width).

    Returns:
        The array as (N, width) float64 and whether the input was one vector.

    Raises:
        ShapeError: wrong shape.
        ValueError (ShapeError): non-finite entries.
    """
    a = float_array(name, x, f"an array of numbers, ({width},) or (N, {width})")
    single = a.ndim == 1
    if single:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != width:
        raise ShapeError(name, np.shape(x), f"({width},) or (N, {width})")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ShapeError(name, np.shape(x), f"finite values (entry {tuple(int(i) for i in bad)} is {a[tuple(bad)]})")
    return a, single
