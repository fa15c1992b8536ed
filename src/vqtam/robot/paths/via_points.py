"""Cartesian via points from a file, turned into joint via points for teaching.

The file (``vqtam teach --via FILE``) is a CSV, one via point per row, in teaching order:

.. code-block:: text

    # x, y, z in metres in the robot's base frame; optional roll, pitch, yaw of the tool
    x,y,z
    0.45,0.00,0.40
    0.45,0.10,0.45

- 3 columns ``x,y,z``: positions, metres; the tool keeps the orientation of the arm's
  working pose (:func:`vqtam.robot.plants.arms.nominal_pose`);
- 6 columns ``x,y,z,roll,pitch,yaw``: with the tool orientation as roll-pitch-yaw angles,
  radians (R = Rz(yaw) Ry(pitch) Rx(roll), the toolbox's ``SE3.RPY`` with order ``"zyx"``);
  name the columns ``roll_deg,pitch_deg,yaw_deg`` to give them in degrees;
- an optional header row of those names (``x_m`` etc. accepted); ``#`` starts a comment;
  blank lines are skipped. Only a regular file of at most :data:`MAX_VIA_BYTES` of UTF-8
text is read (a FIFO, ``/dev/zero`` or a UTF-16 file is refused naming the file).

:func:`joint_via_points` solves them in order with :func:`vqtam.robot.paths.ik.ik_path` (the
toolbox's ``ikine_LM``, continuity from the previous via point, limits with a 5 deg margin); a
point out of reach raises :class:`vqtam.robot.paths.ik.UnreachableError` naming it (its index in
the file's via points, 0 first, and its coordinates).
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from ...io.safe import read_text, shorten
from .ik import ik_path

__all__ = ["MAX_VIA_BYTES", "joint_via_points", "read_via_points"]

#: Largest via-point file read, bytes (a million via points of six columns fit).
MAX_VIA_BYTES = 64 << 20

_POSITION = ("x", "y", "z")
_ANGLES = ("roll", "pitch", "yaw")


def _column(name: str) -> str:
    low = name.strip().lower()
    return low[:-2] if low.endswith("_m") else low


def read_via_points(path) -> tuple[np.ndarray, np.ndarray | None]:
    """Read a via-point file (format in the module docstring).

    Returns
    -------
    points : ndarray, shape (n_points, 3)
        Metres.
    rpy : ndarray, shape (n_points, 3), or None
        Roll, pitch, yaw, radians; None for a 3-column file.

    Raises
    ------
    ValueError
        Naming the file and the line: no rows, a row of another length, a value that is not
        a finite number, an unknown header.
    OSError
        The file cannot be read.
    """
    path = Path(path)
    text = read_text(path, MAX_VIA_BYTES, "via-point file")  # regular, bounded, UTF-8
    lines = list(enumerate(text.splitlines(), start=1))
    rows: list[tuple[int, list[str]]] = []
    for n, line in lines:
        text = line.split("#", 1)[0].strip()
        if text:
            rows.append((n, [c.strip() for c in next(csv.reader([text]))]))
    if not rows:
        raise ValueError(f"{path}: no via points (expected rows of x,y,z[,roll,pitch,yaw])")
    degrees = False
    n_cols = None
    first_line, first = rows[0]
    if not _is_number(first[0]):
        names = [_column(c) for c in first]
        plain = [c.removesuffix("_deg").removesuffix("_rad") for c in names]
        if plain not in (list(_POSITION), list(_POSITION + _ANGLES)):
            raise ValueError(
                f"{path}:{first_line}: header {shorten(','.join(first))!r} is not x,y,z or "
                "x,y,z,roll,pitch,yaw (optionally x_m.., roll_deg.. or roll_rad..)"
            )
        degrees = any(c.endswith("_deg") for c in names[3:])
        n_cols = len(names)
        rows = rows[1:]
        if not rows:
            raise ValueError(f"{path}: a header but no via points")
    n_cols = n_cols or len(rows[0][1])
    if n_cols not in (3, 6):
        raise ValueError(
            f"{path}:{rows[0][0]}: {n_cols} columns; expected 3 (x,y,z, metres) or 6 "
            "(x,y,z,roll,pitch,yaw)"
        )
    data = np.empty((len(rows), n_cols))
    for k, (n, cells) in enumerate(rows):
        if len(cells) != n_cols:
            raise ValueError(f"{path}:{n}: {len(cells)} values, expected {n_cols}")
        for j, cell in enumerate(cells):
            try:
                value = float(cell)
            except ValueError:
                raise ValueError(f"{path}:{n}: {shorten(cell)!r} is not a number") from None
            if not np.isfinite(value):
                raise ValueError(f"{path}:{n}: {shorten(cell)!r} is not a finite number")
            data[k, j] = value
    rpy = None
    if n_cols == 6:
        rpy = np.deg2rad(data[:, 3:]) if degrees else data[:, 3:].copy()
    return data[:, :3].copy(), rpy


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def joint_via_points(robot: Any, points, rpy=None, *, q0=None, seed: int = 0) -> np.ndarray:
    """Joint via points for Cartesian ones, in order (see :func:`vqtam.robot.paths.ik.ik_path`).

    Parameters
    ----------
    robot : str or roboticstoolbox robot
    points : array_like, shape (n_points, 3)
        Metres, base frame.
    rpy : array_like, shape (n_points, 3), optional
        Roll, pitch, yaw of the tool, radians; default the working pose's orientation.
    q0 : array_like, shape (n_joints,), optional
        The state before the first via point; default the arm's working pose.

    Returns
    -------
    ndarray, shape (n_points, n_joints)
        Radians.

    Raises
    ------
    UnreachableError
        A via point out of reach (its index and coordinates in the message).
    """
    rotations = None
    if rpy is not None:
        from spatialmath import SE3

        angles = np.asarray(rpy, dtype=float).reshape(-1, 3)
        rotations = np.array([SE3.RPY(a, order="zyx").R for a in angles])
    return ik_path(robot, points, rotations, q0=q0, what="via point", seed=seed)
