"""The MuJoCo plant's per-step collision check and its protective stop.

The obstacles carry ``margin = clearance``, so MuJoCo reports an arm-obstacle pair closer than
the clearance as a contact; :class:`CollisionWatch` finds it at every physics step and stops
the arm (:class:`ProtectiveStop`, reason ``"collision"``), braking it where the encoders read.
The arm's self-collision pairs (the supervisor's, as explicit ``<pair>`` contacts with
``margin = SELF_MARGIN``, :func:`~vqtam.robot.plants.mujoco.geoms.add_self_pairs`) stop it the
same way when two of its capsules come within that margin. Contacts the file's own geoms make
with each other (an MJCF arm without a toolbox model, :func:`~vqtam.robot.plants.mujoco.puma.
plant_from_file`) are simulated, not watched.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["CollisionWatch", "ProtectiveStop"]


class ProtectiveStop(RuntimeError):
    """The plant stopped the arm itself; ``stop_reason`` is a key of ``STOP_REASONS``."""

    def __init__(self, stop_reason: str, message: str) -> None:
        super().__init__(message)
        self.stop_reason = stop_reason


class CollisionWatch:
    """Mixin of :class:`~vqtam.robot.plants.mujoco.plant.MujocoPlant`: obstacles, contacts, the
    stop.

    Uses the plant's ``model``, ``data``, ``_mj``, ``sim_time``, ``min_distance`` and
    ``_hold_here`` (the servo's brake); sets ``stopped``.
    """

    def _watch_obstacles(self, model: Any) -> None:
        """Find the obstacle geoms (contype 0, conaffinity set) and the clearance (m).

        Without obstacles and self-collision pairs MuJoCo's contact detection is switched off
        (nothing to watch).
        """
        self._obstacle_geoms = {
            g
            for g in range(model.ngeom)
            if model.geom_contype[g] == 0 and model.geom_conaffinity[g]
        }
        self.clearance = float(
            max((model.geom_margin[g] for g in self._obstacle_geoms), default=0)
        )
        self._self_pairs = {
            frozenset((int(a), int(b)))
            for a, b in zip(model.pair_geom1, model.pair_geom2, strict=True)
        }
        self._self_margin = float(np.max(model.pair_margin)) if model.npair else 0.0
        if not self._obstacle_geoms and not self._self_pairs:
            model.opt.disableflags |= int(self._mj.mjtDisableBit.mjDSBL_CONTACT)

    def _contact(self) -> tuple[float, int, int] | None:
        """The closest arm-obstacle contact within the clearance, or self-collision pair within
        its margin: (distance m, geom, geom)."""
        d = self.data
        obs = self._obstacle_geoms
        best = None
        pairs = self._self_pairs
        for c in d.contact[: d.ncon] if d.ncon else ():
            g1, g2 = int(c.geom1), int(c.geom2)
            near = (g1 in obs) != (g2 in obs) and c.dist < self.clearance
            mine = c.dist < self._self_margin and frozenset((g1, g2)) in pairs
            if near or mine:  # an obstacle within the clearance, a self pair within its margin
                if best is None or c.dist < best[0]:
                    best = (float(c.dist), g1, g2)
        return best

    def _obstacle_hit(self, hit) -> bool:
        """Whether a hit of :meth:`_contact` is an obstacle's (not a self pair's)."""
        return hit[1] in self._obstacle_geoms or hit[2] in self._obstacle_geoms

    def _stop_for(self, hit) -> None:
        """Protective stop for the contact ``hit``: brake, then raise :class:`ProtectiveStop`."""
        mj = self._mj
        dist, g1, g2 = hit
        if self._obstacle_hit(hit):
            self.min_distance = min(self.min_distance, dist)
        arm, obs = (g2, g1) if g1 in self._obstacle_geoms else (g1, g2)
        self.stopped = "collision"
        name = mj.mj_id2name(self.model, mj.mjtObj.mjOBJ_GEOM, arm) or f"geom {arm}"
        oname = mj.mj_id2name(self.model, mj.mjtObj.mjOBJ_GEOM, obs) or f"geom {obs}"
        t_hit = self.sim_time
        if obs not in self._obstacle_geoms:  # two of the arm's own capsules
            self._hold_here()
            raise ProtectiveStop(
                "collision",
                f"{name} came within {dist:.4f} m of {oname} of the same arm (self-collision) "
                f"at t = {t_hit:.3f} s; protective stop, the arm is held",
            )
        self._hold_here()  # braking: the distance is still watched at every step
        touched = self._touching() or self.min_distance < 0.0
        raise ProtectiveStop(
            "collision",
            f"{name} came within {dist:.3f} m of {oname} (clearance {self.clearance:.3f} m) at "
            f"t = {t_hit:.3f} s; protective stop, the arm is held "
            + ("(it touched while braking)" if touched else "without touching"),
        )

    def _touching(self) -> bool:
        """Whether the arm touches an obstacle now (updating ``min_distance``)."""
        d = self.data
        self._mj.mj_forward(self.model, d)
        obs = self._obstacle_geoms
        for c in d.contact[: d.ncon] if d.ncon else ():
            if (int(c.geom1) in obs) != (int(c.geom2) in obs):
                self.min_distance = min(self.min_distance, float(c.dist))
                if c.dist < 0:
                    return True
        return False
