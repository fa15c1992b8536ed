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
from .curves import crossing_curve
from .estimator import VQTAM
from .io import load
from .memory import delay_embed
from .metrics import nrmse, quantization_error, topographic_error
from .model_selection import LeaveOneDemonstrationOut
from .trajectory import TrajectoryModel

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
