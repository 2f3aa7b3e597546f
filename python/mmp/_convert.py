"""The one argument-conversion layer of the Python API.

Every public function and method passes its arguments through these helpers before they
reach the Rust library (the extension's methods call them too), so that what NumPy users
pass — lists, ints, float32, bool masks, NumPy scalars — is accepted, and anything else
raises ``TypeError`` (wrong kind) or ``ValueError`` (wrong value) **naming the argument**
and what was expected. Integers are range-checked here, by name, before Rust sees them (no
``OverflowError: can't convert negative int to unsigned``).
"""

from __future__ import annotations

import numbers
from typing import Any, Optional, Sequence, Tuple

import numpy as np

#: The largest integer the library takes (an unsigned 64-bit count is capped here).
INT_MAX = 2**63 - 1


def _kind(a: np.ndarray) -> str:
    return a.dtype.kind


def array(
    value: Any,
    name: str,
    dtype: str,
    ndim: Optional[Sequence[int]] = None,
    expected: str = "",
) -> np.ndarray:
    """``value`` as a C-contiguous array of ``dtype`` (``float64``, ``float32``, ``float``
    — float32 kept as it is, anything else as float64 —, ``int64`` or ``bool``) with one of
    the dimensions in ``ndim``.

    * floats accept bool, integer and float arrays (float32 stays float32 when ``dtype`` is
      ``float32``); complex, strings and objects are a ``TypeError``;
    * ``int64`` accepts integer arrays and floats that are whole numbers; fractions and
      values beyond int64 are a ``ValueError`` naming the first index;
    * ``bool`` accepts bool arrays and 0/1 integers.
    """
    what = f" ({expected})" if expected else ""
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name}: expected an array{what}, got a string")
    try:
        a = np.asarray(value)
    except (ValueError, TypeError) as e:  # ragged lists and the like
        raise TypeError(f"{name}: cannot be read as an array{what}: {e}") from None
    k = _kind(a)
    if k in "OUSV":
        raise TypeError(f"{name}: expected numbers{what}, got dtype {a.dtype}")
    if k == "c":
        raise TypeError(f"{name}: complex values are not supported{what}")
    if k == "m" or k == "M":
        raise TypeError(f"{name}: expected numbers{what}, got dtype {a.dtype}")
    if ndim is not None and a.ndim not in ndim:
        dims = " or ".join(f"{d}-D" for d in ndim)
        raise ValueError(f"{name}: expected a {dims} array{what}, got shape {a.shape}")
    if dtype in ("float64", "float32", "float"):
        if dtype in ("float32", "float") and a.dtype == np.float32:
            return np.ascontiguousarray(a)
        if dtype == "float":
            return np.ascontiguousarray(a, dtype=np.float64)
        return np.ascontiguousarray(a, dtype=np.float64 if dtype == "float64" else np.float32)
    if dtype == "int64":
        if k == "f":
            bad = ~np.isfinite(a) | (a != np.round(a))
            if bad.any():
                i = tuple(int(x) for x in np.argwhere(bad)[0])
                raise ValueError(f"{name}{list(i)}: {a[i]} is not a whole number{what}")
            too_big = np.abs(a) > INT_MAX
        elif k == "u":
            too_big = a > INT_MAX
        elif k in "ib":
            too_big = np.zeros(a.shape, bool)
        else:  # pragma: no cover - every kind is handled above
            raise TypeError(f"{name}: expected integers{what}, got dtype {a.dtype}")
        if too_big.any():
            i = tuple(int(x) for x in np.argwhere(too_big)[0])
            raise ValueError(f"{name}{list(i)}: {a[i]} is too large (at most {INT_MAX})")
        return np.ascontiguousarray(a, dtype=np.int64)
    if dtype == "bool":
        if k == "b":
            return np.ascontiguousarray(a)
        if k in "iuf":
            bad = (a != 0) & (a != 1)
            if bad.any():
                i = tuple(int(x) for x in np.argwhere(bad)[0])
                raise ValueError(f"{name}{list(i)}: {a[i]} is not a mask value (0/1, False/True)")
            return np.ascontiguousarray(a, dtype=bool)
    raise ValueError(f"{name}: unsupported dtype {dtype}")  # pragma: no cover


def integer(
    value: Any, name: str, minimum: int = 0, maximum: int = INT_MAX, allow_none: bool = False
) -> Optional[int]:
    """A Python int in [minimum, maximum] (NumPy integers and whole floats accepted; bool,
    fractions and strings are refused)."""
    if value is None and allow_none:
        return None
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}: expected an integer, got {value!r}")
    if isinstance(value, numbers.Integral):
        v = int(value)
    elif isinstance(value, numbers.Real) and float(value).is_integer():
        v = int(value)
    elif isinstance(value, numbers.Real):
        raise ValueError(f"{name}: {value!r} is not a whole number")
    else:
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__} {value!r}")
    if v < minimum or v > maximum:
        hi = "" if maximum == INT_MAX else f" and ≤ {maximum}"
        raise ValueError(f"{name}: {v} is out of range (expected ≥ {minimum}{hi})")
    return v


def number(value: Any, name: str, allow_none: bool = False, finite: bool = True) -> Optional[float]:
    """A Python float (NumPy scalars accepted; strings, complex and None refused; NaN and
    ±inf refused unless ``finite=False``)."""
    if value is None and allow_none:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a number, got {type(value).__name__} {value!r}")
    v = float(value)
    if finite and not np.isfinite(v):
        raise ValueError(f"{name}: {v} is not finite")
    return v


def cell(value: Any, name: str) -> Tuple[int, int]:
    """A (row, col) pair of non-negative integers (tuple, list or array)."""
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name}: expected a (row, col) pair, got a string")
    try:
        parts = list(value)
    except TypeError:
        raise TypeError(f"{name}: expected a (row, col) pair, got {value!r}") from None
    if len(parts) != 2:
        raise ValueError(f"{name}: expected a (row, col) pair, got {len(parts)} values")
    return (integer(parts[0], f"{name}[0]"), integer(parts[1], f"{name}[1]"))


def names(value: Any, name: str) -> list:
    """A list of strings (a single string is refused: it would become one name per letter)."""
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name}: expected a list of names, got the string {value!r}")
    try:
        out = list(value)
    except TypeError:
        raise TypeError(f"{name}: expected a list of names, got {value!r}") from None
    for i, n in enumerate(out):
        if not isinstance(n, str):
            raise TypeError(f"{name}[{i}]: expected a string, got {type(n).__name__} {n!r}")
    return out


def keys(d: Any, name: str, allowed: Sequence[str]) -> None:
    """Refuses keys of the mapping ``d`` outside ``allowed``, naming the key and the keys
    allowed (the rule of the JSON readers, which refuse unknown fields)."""
    unknown = [k for k in d if k not in allowed]
    if unknown:
        raise ValueError(
            f"{name}: unknown key {unknown[0]!r} (allowed: {', '.join(allowed)})"
        )


def finite(a: np.ndarray, name: str) -> None:
    """Refuses NaN and ±inf in an array, naming the first index: ``name[i, j]: nan is not
    finite``."""
    bad = ~np.isfinite(a)
    if bad.any():
        i = [int(x) for x in np.argwhere(bad)[0]]
        raise ValueError(f"{name}{i}: {a[tuple(i)]} is not finite")


def text(value: Any, name: str, allow_none: bool = True) -> Optional[str]:
    """A string argument (``None`` allowed unless ``allow_none=False``)."""
    if value is None and allow_none:
        return None
    if not isinstance(value, str):
        raise TypeError(f"{name}: expected a string, got {type(value).__name__} {value!r}")
    return value
