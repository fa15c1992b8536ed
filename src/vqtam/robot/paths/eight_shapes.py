"""The four eights' curves before placement: lemniscates in front of the PUMA 560, metres.

The paths of the table in :mod:`vqtam.robot.paths.eights`, sampled at u_k = 2 pi k / 8,
k = 0..7, with the crossing at u = 0 and u = pi (the ninth state, the closing repeat, is added
when an eight is solved). :func:`_shape_parts` gives each as a centre and offsets, so
:mod:`vqtam.robot.paths.placement` can move and scale it into another arm's workspace.
"""

from __future__ import annotations

import numpy as np

from .eight_states import _N_CYCLE


def _gerono(u: np.ndarray) -> np.ndarray:
    """Gerono lemniscate (sin u, sin u cos u): crossing at u = 0, pi; unit half-width."""
    return np.column_stack([np.sin(u), np.sin(u) * np.cos(u)])


def _bernoulli(u: np.ndarray) -> np.ndarray:
    """Bernoulli lemniscate with the crossing at u = 0, pi; unit half-width."""
    d = 1.0 + np.cos(u) ** 2
    return np.column_stack([np.sin(u) / d, np.sin(u) * np.cos(u) / d])


def _shape_parts() -> dict[str, tuple[str, np.ndarray, np.ndarray]]:
    """name -> (description, centre (3,), offsets (8, 3)): the eights before placement.

    The centre is where the PUMA's eights lie (base frame, metres); the offsets are the
    shape, with the crossing (offset row 0) at zero, so a placed eight starts where the arm is.
    """
    u = 2.0 * np.pi * np.arange(_N_CYCLE) / _N_CYCLE
    g, b = _gerono(u), _bernoulli(u)
    zero = np.zeros(_N_CYCLE)
    return {
        "vertical_gerono": (
            "Gerono lemniscate in the vertical y-z plane facing the robot, 0.40 m wide, "
            "0.30 m tall, lobes left and right",
            np.array([0.55, -0.15, 0.45]),
            np.column_stack([zero, 0.20 * g[:, 0], 0.30 * g[:, 1]]),
        ),
        "horizontal_bernoulli": (
            "Bernoulli lemniscate in the horizontal x-y plane, 0.60 m wide, lobes left and right",
            np.array([0.55, -0.15, 0.50]),
            np.column_stack([0.45 * b[:, 1], 0.30 * b[:, 0], zero]),
        ),
        "sagittal_gerono": (
            "Gerono lemniscate in the sagittal x-z plane, 0.40 m tall, lobes up and down, "
            "reaching 0.12 m forward and back",
            np.array([0.52, -0.15, 0.50]),
            np.column_stack([0.24 * g[:, 1], zero, 0.20 * g[:, 0]]),
        ),
        "saddle_3d": (
            "eight on a saddle: Gerono lemniscate in y-z, 0.44 m wide, whose lobes bend 0.16 m "
            "toward the robot (x varies as cos 2u): no plane contains it",
            np.array([0.55, -0.15, 0.45]),
            np.column_stack([0.08 * (np.cos(2 * u) - 1.0), 0.22 * g[:, 0], 0.26 * g[:, 1]]),
        ),
    }


def _shapes() -> dict[str, tuple[str, np.ndarray]]:
    """name -> (description, the PUMA eight's 8 points (8, 3), metres)."""
    return {name: (d, c + off) for name, (d, c, off) in _shape_parts().items()}
