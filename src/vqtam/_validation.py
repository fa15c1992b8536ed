"""Input checks shared by the public functions.

Every check raises :class:`ValueError` (or :class:`TypeError` for the wrong kind of object) whose
message names the parameter, the value received and what was expected, so that a user can fix
the call without reading the source.
"""

from __future__ import annotations

import math
import numbers
import os
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "MAX_ABS",
    "as_generator",
    "available_memory",
    "check_array",
    "check_choice",
    "check_fitted",
    "check_int",
    "check_real",
    "check_xy",
    "describe",
]

#: The range policy of every numeric input: finite float64 values with ``|x| <= MAX_ABS``.
#: The map works with squared distances summed over features; below 1e150 they stay finite
#: for any realistic number of features ((2e150)^2 * 1e7 < 1.8e308). Larger values would
#: overflow to inf and give a map of NaN weights, so they are refused (rescale the data).
MAX_ABS = 1e150


def describe(value: Any) -> str:
    """Short description of a value for error messages."""
    if isinstance(value, np.ndarray):
        return f"array of shape {value.shape} and dtype {value.dtype}"
    from .io.safe import shorten

    return shorten(value, 60)


def check_array(
    value: Any,
    name: str,
    *,
    ndim: int | tuple[int, ...] = 2,
    min_rows: int = 1,
    n_cols: int | None = None,
    copy: bool = False,
    max_abs: float | None = MAX_ABS,
    contiguous: bool = True,
    check_values: bool = True,
) -> np.ndarray:
    """Convert ``value`` to a finite float64 C-contiguous array and check its shape.

    The one dtype and range policy of every entry point: real numbers (complex values are
    refused, never silently cut to their real part), finite, ``|x| <= max_abs``.

    Parameters
    ----------
    value : array_like
        What the user passed.
    name : str
        The parameter name used in error messages.
    ndim : int or tuple of int
        Accepted numbers of dimensions.
    min_rows : int
        Minimum length of the first axis.
    n_cols : int, optional
        Required length of the second axis (2-D arrays only).
    copy : bool
        Always return a new array.
    max_abs : float or None, default=MAX_ABS
        Largest magnitude accepted (the range policy); None: any finite value.
    contiguous : bool, default=True
        False: a float64 array is returned as it is laid out (a strided view is not copied;
        for a caller that copies it once into an array of its own).
    check_values : bool, default=True
        False: the values are not checked (finite, in range); the caller checks them on its
        copy with :func:`check_finite`.

    Returns
    -------
    ndarray of float64
    """
    if isinstance(value, (str, bytes)) or value is None:
        raise TypeError(f"{name} must be an array of numbers, got {describe(value)}")
    arr = _as_real(value, name)
    try:
        arr = np.array(arr, dtype=np.float64, copy=copy or None, order="C" if contiguous else "K")
    except (TypeError, ValueError, OverflowError) as exc:
        kind = TypeError if isinstance(exc, TypeError) else ValueError
        raise kind(
            f"{name} must be an array of real numbers, got {describe(value)} ({exc})"
        ) from None
    ndims = (ndim,) if isinstance(ndim, int) else tuple(ndim)
    if arr.ndim not in ndims:
        want = " or ".join(f"{d}-D" for d in ndims)
        raise ValueError(f"{name} must be a {want} array, got an array of shape {arr.shape}")
    if arr.shape[0] < min_rows if arr.ndim else False:
        raise ValueError(
            f"{name} must have at least {min_rows} row(s), got an array of shape {arr.shape}"
        )
    if arr.ndim == 2 and arr.shape[1] == 0:
        raise ValueError(f"{name} must have at least one column, got shape {arr.shape}")
    if n_cols is not None and arr.ndim == 2 and arr.shape[1] != n_cols:
        raise ValueError(f"{name} must have {n_cols} columns, got an array of shape {arr.shape}")
    if check_values:
        check_finite(arr, name, max_abs=max_abs)
    return arr


def _as_real(value: Any, name: str) -> Any:
    """``value`` unchanged, unless it holds complex numbers, object cells or non-numbers."""
    if isinstance(value, np.ndarray) and value.dtype.kind in "fiub":
        return value  # the common case, at no cost
    if isinstance(value, np.ndarray):
        arr = value
    else:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", np.exceptions.ComplexWarning)
                arr = np.asarray(value)
        except (TypeError, ValueError, OverflowError, np.exceptions.ComplexWarning) as exc:
            raise ValueError(
                f"{name} must be an array of real numbers, got {describe(value)} ({exc})"
            ) from None
    if np.iscomplexobj(arr):
        raise ValueError(  # ValueError, as scikit-learn's checks expect
            f"{name} must hold real numbers, got complex values ({describe(arr)}); "
            "pass the real part (x.real) or split real and imaginary parts into columns"
        )
    if arr.dtype.kind not in "biuf":
        if arr.dtype.kind == "O" and arr.size:
            # a list of numbers with a complex or non-numeric cell somewhere
            for cell in arr.flat:
                if isinstance(cell, complex | np.complexfloating):
                    raise ValueError(f"{name} must hold real numbers, got the complex {cell!r}")
        if arr.dtype.kind not in "O":
            raise ValueError(f"{name} must be an array of real numbers, got {describe(value)}")
    return arr


def in_range(arr: np.ndarray, max_abs: float | None = MAX_ABS) -> bool:
    """Whether every value of ``arr`` is finite and (``max_abs``) inside the range policy.

    Two reductions, no temporary ``|arr|``: the largest and the smallest value are both
    finite and inside the range exactly when every value is (a NaN makes both NaN). Fast on
    C-contiguous arrays (a strided view reads several times slower)."""
    if not arr.size:
        return True
    hi, lo = float(arr.max()), float(arr.min())
    limit = math.inf if max_abs is None else max_abs
    return math.isfinite(hi) and math.isfinite(lo) and max(hi, -lo) <= limit


def check_finite(arr: np.ndarray, name: str, *, max_abs: float | None = MAX_ABS) -> None:
    """Raise ValueError if ``arr`` holds NaN, inf, or (``max_abs``) values beyond the range."""
    if in_range(arr, max_abs):
        return
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(
            f"{name} must contain only finite values (no NaN or infinity); "
            f"found {arr[tuple(bad)]} at index {tuple(int(b) for b in bad)}"
        )
    bad = np.argwhere(np.abs(arr) > max_abs)[0]
    raise ValueError(
        f"{name} must contain values with |x| <= {max_abs:g} (larger ones overflow the "
        f"squared distances of the map); found {arr[tuple(bad)]:g} at index "
        f"{tuple(int(b) for b in bad)}: rescale the data"
    )


_NO_Y = object()


def record_n_features(estimator: Any, X: np.ndarray) -> None:
    """Record ``n_features_in_`` of checked inputs, as ``check_xy(..., reset=True)`` does."""
    _n_features(estimator, X, True)


def check_xy(
    estimator: Any,
    X: Any,
    y: Any = _NO_Y,
    *,
    reset: bool | None = True,
    contiguous: bool = True,
    check_values: bool = True,
    **kwargs: Any,
):
    """Checked ``X`` (and ``y``) for an estimator, as scikit-learn's ``validate_data``.

    ``X`` must be 2-D (n_samples, n_features) and ``y`` 1-D or 2-D with as many rows; both
    real, finite and inside the range policy (:data:`MAX_ABS`), converted to C-contiguous
    float64 by :func:`check_array`, with one-line messages naming ``X`` or ``y`` first that
    keep the phrases of scikit-learn's conventions ("Reshape your data", "0 sample(s)",
    "Complex data not supported"). Then what ``validate_data`` adds for such arrays:
    ``reset=True`` records ``n_features_in_`` (and drops a stale ``feature_names_in_``: the
    checked array carries no names), ``reset=False`` checks the number of features against
    it with scikit-learn's message. ``validate_data`` itself is called only for options this
    function does not cover: its checks of arrays already checked here cost 0.2 ms a call,
    a tenth of a whole fit of the paper's map.

    Parameters
    ----------
    estimator : BaseEstimator
    X : array_like, shape (n_samples, n_features)
    y : array_like, shape (n_samples,) or (n_samples, n_outputs); omit it for predict
    reset : bool or None
        True in ``fit``: record ``n_features_in_``; False: check it; None: neither (a caller
        that checks the values itself records it after, with :func:`record_n_features`).
    contiguous : bool, default=True
        False: float64 inputs come back as laid out, not copied (``fit`` copies them once
        into its joined training array).
    check_values : bool, default=True
        False: finite values and the range are left to the caller (:func:`check_finite` on
        its copy; ``fit`` checks the joined array in one pass).
    **kwargs
        ``multi_output=True`` and ``y_numeric`` (met by the float64 ``y``); anything else
        is passed to ``validate_data`` with ``y``.
    """
    name = type(estimator).__name__
    Xc = _sk_array(X, "X", contiguous=contiguous, check_values=check_values)
    if y is _NO_Y:
        _n_features(estimator, Xc, reset)
        return Xc
    if y is None:
        raise ValueError(
            f"y is required: {name} requires y to be passed, but the target y is None"
        )
    yc = _sk_array(y, "y", ndim=(1, 2), contiguous=contiguous, check_values=check_values)
    if len(yc) != len(Xc):
        raise ValueError(
            f"X and y must have the same number of rows (samples), got {len(Xc)} and {len(yc)}: "
            f"Found input variables with inconsistent numbers of samples: [{len(Xc)}, {len(yc)}]"
        )
    if kwargs.get("multi_output") is not True or set(kwargs) - {"multi_output", "y_numeric"}:
        from sklearn.utils.validation import validate_data

        return validate_data(estimator, Xc, yc, reset=reset, dtype=np.float64, **kwargs)
    _n_features(estimator, Xc, reset)
    return Xc, yc


def _n_features(estimator: Any, X: np.ndarray, reset: bool | None) -> None:
    """``validate_data``'s bookkeeping for a checked 2-D float64 ``X`` without names."""
    if reset is None:
        return
    if reset:
        estimator.n_features_in_ = X.shape[1]
        if hasattr(estimator, "feature_names_in_"):
            delattr(estimator, "feature_names_in_")
        return
    want = getattr(estimator, "n_features_in_", None)
    if want is not None and X.shape[1] != want:
        raise ValueError(
            f"X has {X.shape[1]} features, but {type(estimator).__name__} "
            f"is expecting {want} features as input."
        )


def _sk_array(
    value: Any,
    name: str,
    ndim: int | tuple[int, ...] = 2,
    contiguous: bool = True,
    check_values: bool = True,
) -> np.ndarray:
    """:func:`check_array` with scikit-learn's key phrases added to the shape messages."""
    try:
        arr = check_array(
            value, name, ndim=ndim, min_rows=0, contiguous=contiguous, check_values=check_values
        )
    except ValueError as exc:
        text = str(exc)
        if "complex" in text:
            raise ValueError(f"{text}: Complex data not supported") from None
        if "at least one column" in text:
            shape = np.shape(value)
            raise ValueError(
                f"{name} must have at least one feature (column): Found array with 0 "
                f"feature(s) (shape={shape}) while a minimum of 1 is required."
            ) from None
        if "must be a 2-D array" in text:
            raise ValueError(
                f"{text}. Reshape your data: X.reshape(-1, 1) for a single feature, "
                "X.reshape(1, -1) for a single sample"
            ) from None
        raise
    if arr.shape[0] == 0:
        raise ValueError(
            f"{name} must have at least one sample (row): Found array with 0 sample(s) "
            f"(shape={arr.shape}) while a minimum of 1 is required."
        )
    if arr.ndim == 2 and arr.shape[1] == 0:
        raise ValueError(
            f"{name} must have at least one feature (column): Found array with 0 feature(s) "
            f"(shape={arr.shape}) while a minimum of 1 is required."
        )
    return arr


def available_memory() -> int:
    """Bytes this process can still allocate: MemAvailable, capped by a cgroup limit."""
    avail = None
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    if avail is None:
        try:
            avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (OSError, ValueError, AttributeError):
            avail = 1 << 40
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        used = int(Path("/sys/fs/cgroup/memory.current").read_text().strip())
        if limit != "max":
            avail = min(avail, int(limit) - used)
    except (OSError, ValueError):
        pass
    return max(int(avail), 0)


def check_int(
    value: Any, name: str, *, minimum: int | None = None, maximum: int | None = None
) -> int:
    """Check that ``value`` is an integer (not a bool) in [``minimum``, ``maximum``]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {describe(value)}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be an integer <= {maximum}, got {value}")
    return value


def check_real(
    value: Any,
    name: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Check that ``value`` is a finite real number inside the given interval."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {describe(value)}")
    value = float(value)
    bad = not np.isfinite(value)
    if low is not None:
        bad |= value <= low if low_open else value < low
    if high is not None:
        bad |= value >= high if high_open else value > high
    if bad:
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        interval = ("(" if low_open or low is None else "[") + f"{lo}, {hi}"
        interval += ")" if high_open or high is None else "]"
        raise ValueError(f"{name} must be a finite number in {interval}, got {value!r}")
    return value


def check_choice(value: Any, name: str, choices: Mapping[str, Any] | Iterable[str]) -> str:
    """Check that ``value`` is one of the names in ``choices``; list them if not."""
    names = list(choices)
    if not isinstance(value, str) or value not in names:
        raise ValueError(
            f"{name} must be one of {', '.join(repr(n) for n in names)}; got {describe(value)}"
        )
    return value


def check_fitted(obj: Any, attribute: str) -> None:
    """Raise scikit-learn's ``NotFittedError`` (a ValueError) if ``obj`` has no ``attribute``."""
    if not hasattr(obj, attribute):
        from sklearn.exceptions import NotFittedError

        raise NotFittedError(
            f"this {type(obj).__name__} is not fitted yet; call fit(...) before using it"
        )


def as_generator(random_state: Any) -> np.random.Generator:
    """A numpy Generator from None, an int, a Generator or a legacy RandomState."""
    if isinstance(random_state, np.random.Generator):
        return random_state
    if isinstance(random_state, np.random.RandomState):
        return np.random.default_rng(random_state.randint(0, 2**31 - 1))
    if random_state is None or (
        isinstance(random_state, (int, np.integer)) and not isinstance(random_state, bool)
    ):
        if random_state is not None and random_state < 0:
            raise ValueError(f"random_state must be a non-negative int, got {random_state}")
        return np.random.default_rng(random_state)
    raise TypeError(
        f"random_state must be None, an int or a numpy Generator, got {describe(random_state)}"
    )
