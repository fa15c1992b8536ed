"""Obstacles the supervisor keeps the arm away from: a floor plane, boxes and spheres.

Each obstacle gives the signed distance of points to its surface (metres, negative inside);
the arm collides when a point along it (:func:`vqtam.robot.plants.kinematics.arm_points`, from the
toolbox's forward kinematics) comes closer than the link radius. On the command line an
obstacle is a string:

==========================================  ===========================================
``floor:z=Z`` (or ``floor:Z``)              the half-space below height Z
``sphere:X,Y,Z,R``                          a ball of centre (X, Y, Z) and radius R
``box:XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX``       an axis-aligned box
==========================================  ===========================================

all in metres in the robot's base frame, each coordinate and size finite and at most
:data:`MAX_EXTENT_M` in magnitude (a sphere of radius 1e308 overflowed MuJoCo's geometry).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._validation import describe
from ...io.safe import shorten

#: Largest magnitude of an obstacle's coordinates and sizes, metres.
MAX_EXTENT_M = 1_000.0

__all__ = [
    "MAX_EXTENT_M",
    "OBSTACLE_KINDS",
    "Box",
    "Floor",
    "Obstacle",
    "Sphere",
    "parse_obstacle",
]


class Obstacle:
    """Base class: ``signed_distance(points (m, 3)) -> (m,)``, metres, negative inside."""

    def signed_distance(self, points: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError


@dataclass(frozen=True)
class Floor(Obstacle):
    """Everything below the horizontal plane at height ``z`` (metres)."""

    z: float

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        return np.asarray(points)[:, 2] - self.z

    def __str__(self) -> str:
        return f"floor:z={self.z:g}"


@dataclass(frozen=True)
class Sphere(Obstacle):
    """A ball of centre ``center`` (3,) and radius ``radius``, metres."""

    center: tuple[float, float, float]
    radius: float

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        return np.linalg.norm(np.asarray(points) - np.asarray(self.center), axis=1) - self.radius

    def __str__(self) -> str:
        return "sphere:" + ",".join(f"{v:g}" for v in (*self.center, self.radius))


@dataclass(frozen=True)
class Box(Obstacle):
    """An axis-aligned box from ``lower`` (3,) to ``upper`` (3,), metres."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        lo, hi = np.asarray(self.lower), np.asarray(self.upper)
        centre, half = (lo + hi) / 2.0, (hi - lo) / 2.0
        d = np.abs(np.asarray(points) - centre) - half
        outside = np.linalg.norm(np.maximum(d, 0.0), axis=1)
        inside = np.minimum(d.max(axis=1), 0.0)
        return outside + inside

    def __str__(self) -> str:
        return "box:" + ",".join(f"{v:g}" for v in (*self.lower, *self.upper))


def _numbers(spec: str, body: str, count: int, form: str) -> list[float]:
    shown = shorten(spec)
    parts = [p.strip() for p in body.split(",")] if body.strip() else []
    if len(parts) != count:
        raise ValueError(
            f"obstacle {shown!r}: expected {form} ({count} numbers), got {len(parts)}"
        )
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ValueError(f"obstacle {shown!r}: expected {form} with numbers in metres") from None
    if not all(np.isfinite(values)):
        raise ValueError(f"obstacle {shown!r}: the numbers must be finite")
    if any(abs(v) > MAX_EXTENT_M for v in values):
        raise ValueError(
            f"obstacle {shown!r}: every number must be within +-{MAX_EXTENT_M:g} m, got "
            f"{max(values, key=abs):g}"
        )
    return values


def _floor(spec: str, body: str) -> Floor:
    body = body.strip()
    if body.startswith("z="):
        body = body[2:]
    (z,) = _numbers(spec, body, 1, "floor:z=Z")
    return Floor(z)


def _sphere(spec: str, body: str) -> Sphere:
    x, y, z, r = _numbers(spec, body, 4, "sphere:X,Y,Z,R")
    if r <= 0:
        raise ValueError(f"obstacle {shorten(spec)!r}: the radius must be > 0, got {r:g}")
    return Sphere((x, y, z), r)


def _box(spec: str, body: str) -> Box:
    v = _numbers(spec, body, 6, "box:XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX")
    lo, hi = v[:3], v[3:]
    if any(a >= b for a, b in zip(lo, hi, strict=True)):
        raise ValueError(f"obstacle {shorten(spec)!r}: every minimum must be below its maximum")
    return Box(tuple(lo), tuple(hi))


#: Obstacle kinds of the string specs: kind -> parser.
OBSTACLE_KINDS = {"floor": _floor, "sphere": _sphere, "box": _box}


def parse_obstacle(spec) -> Obstacle:
    """An :class:`Obstacle` from a spec string (see the module docstring), or one as is.

    Raises
    ------
    ValueError
        Unknown kind (the message lists the valid ones) or malformed numbers.
    """
    if isinstance(spec, Obstacle):
        return spec
    if not isinstance(spec, str):
        raise TypeError(f"obstacle must be a spec string or an Obstacle, got {describe(spec)}")
    kind, sep, body = spec.partition(":")
    kind = kind.strip().lower()
    if not sep or kind not in OBSTACLE_KINDS:
        raise ValueError(
            f"unknown obstacle spec {shorten(spec)!r}; expected one of floor:z=Z, sphere:X,Y,Z,R, "
            "box:XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX (metres, base frame)"
        )
    return OBSTACLE_KINDS[kind](spec, body)
