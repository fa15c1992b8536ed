"""Where the toolbox arms' link meshes come from: rtb-data's STL files, placed in the link frames.

:func:`mesh_files` names the files of an arm (the PUMA 560's
``meshes/UNIMATE/puma560/link{0..6}.stl``, link 0 the pedestal and link 6 the wrist flange
with its gripper; the Panda's ``meshes/FRANKA-EMIKA/Panda/link{0..7}.stl`` and its hand with
the fingers both closed and fully open), :func:`link_meshes` reads them from the installed
rtb-data (nothing is downloaded) into one triangle array per link. An arm without meshes (the
UR models) has none: :mod:`vqtam.robot.plants.arm_geometry` gives it skeleton capsules.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["link_meshes", "mesh_files"]


def _rt(z: float = 0.0, yaw: float = 0.0, y: float = 0.0) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = [0.0, y, z]
    return T


def mesh_files(name: str) -> list[tuple[int, str, np.ndarray, str]] | None:
    """(link, file in rtb-data's meshes, placement in the link's frame, label) of an arm."""
    name = name.replace(" ", "").replace("_", "").lower()  # the toolbox's "Puma 560" too
    if name == "puma560":
        labels = ["pedestal", *(f"link {i}" for i in range(1, 6)), "link 6 (gripper)"]
        return [(i, f"UNIMATE/puma560/link{i}.stl", np.eye(4), labels[i]) for i in range(7)]
    if name == "panda":
        out = [(0, "FRANKA-EMIKA/Panda/link0.stl", np.eye(4), "base")]
        out += [
            (i, f"FRANKA-EMIKA/Panda/link{i}.stl", np.eye(4), f"link {i}") for i in range(1, 8)
        ]
        hand = _rt(0.107, -np.pi / 4)  # the flange, 107 mm along z7, the hand at -45 deg
        out.append((7, "FRANKA-EMIKA/Panda/hand.stl", hand, "link 7 (hand)"))
        for w in (0.0, 0.04):  # the fingers closed and fully open (the URDF's range)
            out.append((7, "FRANKA-EMIKA/Panda/finger.stl", hand @ _rt(0.0584, 0, w), "finger"))
            out.append(
                (7, "FRANKA-EMIKA/Panda/finger.stl", hand @ _rt(0.0584, np.pi, -w), "finger")
            )
        return out
    return None


def _mesh_root() -> Path:
    from roboticstoolbox.tools.data import rtb_path_to_datafile  # the rtb-data package

    return Path(rtb_path_to_datafile("meshes"))


def link_meshes(name: str) -> dict[int, tuple[np.ndarray, str]] | None:
    """link -> (triangles (m, 3, 3) in the link's frame, metres; label) of an arm, or None
    when rtb-data has no meshes for it (:func:`mesh_files`)."""
    from .mujoco.geoms import read_stl

    files = mesh_files(name)
    if files is None:
        return None
    root = _mesh_root()
    out: dict[int, list] = {}
    for link, rel, T, label in files:
        tri = read_stl(root / rel)
        tri = tri @ T[:3, :3].T + T[:3, 3]
        out.setdefault(link, [[], label if "finger" not in label else None])
        out[link][0].append(tri)
        if out[link][1] is None or label.startswith("link 7 ("):
            out[link][1] = label
    return {k: (np.concatenate(v[0]), v[1] or f"link {k}") for k, v in out.items()}
