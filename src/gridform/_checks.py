"""Argument checks shared by every public boundary (the one place they are written).

Each function takes the value and the argument's ``name`` (as the user wrote it:
``"workers"`` in the API, ``"--workers"`` on the command line), returns the value
normalised, and raises an :class:`~gridform.exceptions.InvalidInputError` (or the
subclass passed as ``error``) whose message names the argument and the value.
Booleans are never integers here, and nothing is converted with a warning:
complex, string and object values are refused.

Examples
--------
>>> as_int(3, "improve", minimum=0)
3
>>> as_int(-1, "improve", minimum=0)
Traceback (most recent call last):
...
gridform.exceptions.InvalidInputError: improve must be an integer >= 0, got -1
>>> as_shape((2, 3))
(2, 3)
>>> as_choice("fast", "engine", ("auto", "matrix", "fast"))
'fast'
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .exceptions import InvalidInputError

__all__ = [
    "as_bool",
    "as_choice",
    "as_cost_matrix",
    "as_int",
    "as_int_cells",
    "as_optional_int",
    "as_positive_int",
    "as_real_array",
    "as_shape",
    "as_time_limit",
    "as_workers",
    "is_integer",
]


def is_integer(value: Any) -> bool:
    """Is ``value`` a Python or numpy integer (not a bool)?

    >>> is_integer(3), is_integer(True), is_integer(3.0), is_integer(np.int8(3))
    (True, False, False, True)
    """
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def as_int(
    value: Any,
    name: str,
    *,
    minimum: int | None = None,
    error: type[InvalidInputError] = InvalidInputError,
) -> int:
    """``value`` as an ``int`` (``>= minimum`` if given); floats and bools are refused.

    >>> as_int(2.0, "trials")
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: trials must be an integer, got 2.0
    """
    if not is_integer(value):
        what = "an integer" if minimum is None else f"an integer >= {minimum}"
        raise error(f"{name} must be {what}, got {value!r}")
    if minimum is not None and value < minimum:
        raise error(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def as_positive_int(
    value: Any, name: str, *, error: type[InvalidInputError] = InvalidInputError
) -> int:
    """``value`` as an ``int >= 1``.

    >>> as_positive_int(0, "dpi")
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: dpi must be a positive integer, got 0
    """
    if not is_integer(value) or value < 1:
        raise error(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def as_optional_int(value: Any, name: str, *, minimum: int | None = None) -> int | None:
    """``None``, or ``value`` as by :func:`as_int`.

    >>> as_optional_int(None, "workers") is None
    True
    """
    if value is None:
        return None
    if not is_integer(value) or (minimum is not None and value < minimum):
        what = "an integer" if minimum is None else f"an integer >= {minimum}"
        raise InvalidInputError(f"{name} must be {what} or None, got {value!r}")
    return int(value)


def as_bool(value: Any, name: str) -> bool:
    """``value`` as a ``bool``; only ``True``/``False`` (numpy's too) are accepted.

    >>> as_bool("false", "following")
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: following must be True or False, got 'false'
    """
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidInputError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def as_choice(value: Any, name: str, choices: Sequence[str]) -> str:
    """``value`` if it is one of ``choices`` (strings), else a message listing them.

    >>> as_choice("slow", "engine", ("auto", "fast"))
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: engine must be 'auto' or 'fast', got 'slow'
    """
    if not isinstance(value, str) or value not in choices:
        quoted = [repr(c) for c in choices]
        listed = quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]
        raise InvalidInputError(f"{name} must be {listed}, got {value!r}")
    return value


def as_shape(
    value: Any, name: str = "shape", *, error: type[InvalidInputError] = InvalidInputError
) -> tuple[int, int]:
    """A grid shape ``(rows, cols)`` of two integers ``>= 1`` (exact: ``2.5`` is refused).

    Its size is not bounded here; :func:`gridform.limits.check_memory` bounds the
    memory of the job that uses it.

    >>> as_shape((10**18, 10**18))
    (1000000000000000000, 1000000000000000000)
    >>> as_shape((2.5, 3))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: shape must be a pair ... of integers, got (2.5, 3)
    """
    try:
        rows, cols = value
    except (TypeError, ValueError):
        raise error(f"{name} must be a pair (rows, cols), got {value!r}") from None
    ok = all(
        is_integer(v) or (isinstance(v, (float, np.floating)) and math.isfinite(v) and v == int(v))
        for v in (rows, cols)
    )
    if not ok:
        raise error(f"{name} must be a pair (rows, cols) of integers, got {value!r}")
    rows, cols = int(rows), int(cols)
    if rows < 1 or cols < 1:
        raise error(f"{name} must be positive, got ({rows}, {cols})")
    return rows, cols


def as_time_limit(value: Any, name: str = "time_limit") -> float | None:
    """``None`` (no limit) or a finite number of seconds ``> 0``.

    >>> as_time_limit(0, "--time-limit")
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: --time-limit must be a number of seconds > 0, got 0
    """
    if value is None:
        return None
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )
    if not ok or not (value > 0) or not math.isfinite(value):
        raise InvalidInputError(f"{name} must be a number of seconds > 0, got {value!r}")
    return float(value)


def as_workers(value: Any, name: str = "workers") -> int:
    """A number of threads or processes: ``>= 1``, or ``-1`` for every CPU.

    >>> as_workers(2)
    2
    >>> as_workers(-1) == (os.cpu_count() or 1)
    True
    >>> as_workers(0)
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: workers must be a positive integer or -1, got 0
    """
    if not is_integer(value) or (value != -1 and value < 1):
        raise InvalidInputError(f"{name} must be a positive integer or -1, got {value!r}")
    return os.cpu_count() or 1 if value == -1 else int(value)


def as_real_array(
    value: Any, name: str, *, error: type[InvalidInputError] = InvalidInputError
) -> NDArray[Any]:
    """``value`` as a numpy array of bools, integers or floats (nothing else).

    Strings, objects (``None``, ragged lists, integers too large for int64) and
    complex numbers are refused, not converted.

    >>> as_real_array([[1, 2]], "start").dtype.kind
    'i'
    >>> as_real_array([[1j, 2]], "start")
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: start must hold real numbers, got complex values
    """
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError, OverflowError):
        raise error(f"{name} must be a numeric array, got {_short(value)}") from None
    kind = arr.dtype.kind
    if kind == "c":
        raise error(f"{name} must hold real numbers, got complex values")
    if kind not in "biuf":
        raise error(f"{name} must be a numeric array, got {_short(value)}")
    return arr


def as_int_cells(value: Any, name: str) -> NDArray[np.int64]:
    """An ``(N, 2)`` array of integer cells (``N >= 1``; no grid bounds checked).

    >>> as_int_cells([[0, 1], [2, 3]], "start").tolist()
    [[0, 1], [2, 3]]
    >>> as_int_cells([[0.5, 1]], "start")
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: start cells must be integers
    """
    arr = as_real_array(value, name)
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] == 0:
        raise InvalidInputError(f"{name} must be a non-empty (N, 2) array, got shape {arr.shape}")
    if arr.dtype.kind == "f":
        if not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr)):
            raise InvalidInputError(f"{name} cells must be integers")
        if np.abs(arr).max() >= 2.0**62:
            raise InvalidInputError(f"{name} cells must be below 2**62, got {np.abs(arr).max()}")
    return np.ascontiguousarray(arr, dtype=np.int64)


def as_cost_matrix(value: Any, name: str = "cost", *, square: bool = True) -> NDArray[np.float64]:
    """A non-empty 2-D float matrix of costs ``>= 0`` (``inf``: a forbidden pair; no NaN).

    >>> as_cost_matrix([[1, 2], [3, 4]]).tolist()
    [[1.0, 2.0], [3.0, 4.0]]
    >>> as_cost_matrix([[1, 2, 3]])
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: cost must be a square (N, N) matrix, got shape (1, 3)
    >>> as_cost_matrix([[0.0, float("nan")], [1, 1]])
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: cost has NaN at (0, 1)
    """
    arr = as_real_array(value, name)
    if arr.ndim != 2 or arr.size == 0:
        raise InvalidInputError(f"{name} must be a non-empty 2-D matrix, got shape {arr.shape}")
    if square and arr.shape[0] != arr.shape[1]:
        raise InvalidInputError(f"{name} must be a square (N, N) matrix, got shape {arr.shape}")
    arr = arr.astype(np.float64, copy=False)
    for bad, what in ((np.isnan(arr), "NaN"), (arr < 0, "a negative value")):
        if bad.any():
            r, c = (int(v) for v in np.argwhere(bad)[0])
            value_txt = "" if what == "NaN" else f" {float(arr[r, c])!r}"
            raise InvalidInputError(f"{name} has {what}{value_txt} at ({r}, {c})")
    return arr


def _short(value: Any, limit: int = 60) -> str:
    """``repr(value)``, cut to ``limit`` characters (a huge list stays one line)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
