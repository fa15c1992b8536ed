"""A MuJoCo PUMA 560 (and any URDF/MJCF arm) behind the :class:`vqtam.robot.Plant` interface.

- :mod:`~vqtam.robot.plants.mujoco.model`: the PUMA 560 built with ``MjSpec`` from the toolbox's
  data, URDF/MJCF files; its parts (STL meshes, obstacles as geoms, the payload) in
  :mod:`~vqtam.robot.plants.mujoco.geoms`;
- :mod:`~vqtam.robot.plants.mujoco.plant`: :class:`MujocoPlant`, ``command`` and ``track`` and the
  drive's trips, over :mod:`~vqtam.robot.plants.mujoco.servo` (encoders, computed torque with
  torque
  limits, the physics step) and :mod:`~vqtam.robot.plants.mujoco.collision_watch` (the
  per-physics-step collision check, :class:`ProtectiveStop`);
- :mod:`~vqtam.robot.plants.mujoco.puma`: :class:`MujocoPuma` (the PUMA 560 from the toolbox's
  data) and :func:`plant_from_file` (any URDF/MJCF arm); a file arm's toolbox model and
  collision geometry: :mod:`~vqtam.robot.plants.mujoco.packages` (URDF),
  :mod:`~vqtam.robot.plants.mujoco.file_robot` and :mod:`~vqtam.robot.plants.mujoco.file_geoms`
  (MJCF, over :mod:`~vqtam.robot.plants.mujoco.body_tree`), the scene's capsules
  :mod:`~vqtam.robot.plants.mujoco.file_scene`;
- :mod:`~vqtam.robot.plants.mujoco.render`: offscreen rendering to GIF/MP4.

``mujoco`` itself is imported when a model is built, not when this package is. Without a
display, ``MUJOCO_GL`` defaults to ``egl`` here (set it to ``osmesa`` to use OSMesa), since
MuJoCo chooses its OpenGL when it is first imported.
"""

import os as _os

if "DISPLAY" not in _os.environ:
    _os.environ.setdefault("MUJOCO_GL", "egl")

from .plant import MujocoPlant, ProtectiveStop
from .puma import MujocoPuma, plant_from_file

__all__ = ["MujocoPlant", "MujocoPuma", "ProtectiveStop", "plant_from_file"]
