"""vqtam: Vector-Quantized Temporal Associative Memory on Kohonen's Self-Organizing Map.

Learn trajectories (or any NARX time series), predict the next state and reproduce the whole
trajectory in closed loop, as in Barreto & Araujo's VQTAM applied to a PUMA 560.

Public names
------------
VQTAM            the scikit-learn regressor (eqs. 5-10)
TrajectoryModel  tapped delay line + VQTAM: fit, predict_next, rollout (eqs. 11-13)
delay_embed      training pairs of the delay line / NARX regressors (eqs. 4, 9, 12)
nrmse            the paper's error measure (eq. 14)
load             read a saved model
LeaveOneDemonstrationOut  cross-validation over demonstrations (vqtam.model_selection)
crossing_curve   generated self-crossing trajectories (vqtam.curves)
"""

from ._version import __version__

#: Public name -> the module that defines it, imported at the name's first use (PEP 562):
#: ``import vqtam.cli`` then costs numpy, not scikit-learn, scipy.stats and numba (about 2 s
#: of CPU), so that ``vqtam paper`` can start its worker processes while it imports the rest.
_LAZY = {
    "crossing_curve": ".curves",
    "VQTAM": ".estimator",
    "load": ".io",
    "delay_embed": ".memory",
    "nrmse": ".metrics",
    "quantization_error": ".metrics",
    "topographic_error": ".metrics",
    "LeaveOneDemonstrationOut": ".model_selection",
    "TrajectoryModel": ".trajectory",
}


def __getattr__(name: str):
    import importlib
    import importlib.util

    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
    elif not name.startswith("__") and importlib.util.find_spec(f"{__name__}.{name}"):
        # a submodule used as an attribute (``import vqtam; vqtam.memory``), as when this
        # file imported the public names' modules eagerly
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


__all__ = [
    "VQTAM",
    "LeaveOneDemonstrationOut",
    "TrajectoryModel",
    "__version__",
    "crossing_curve",
    "delay_embed",
    "load",
    "nrmse",
    "quantization_error",
    "topographic_error",
]
