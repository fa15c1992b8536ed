"""Draw an arm's link meshes and the collision capsules that contain them (two side views).

The supervisor and the MuJoCo scene check these capsules (:mod:`vqtam.robot.plants.arm_geometry`);
this figure is how to see the fit. Run::

    PYTHONPATH=src python examples/plot_collision_capsules.py [ARM] [Q1,..,QN_DEG] [OUT.png]
"""

from __future__ import annotations

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from vqtam.robot.plants.arm_geometry import _fkine_frames, arm_geometry
from vqtam.robot.plants.arms import nominal_pose, resolve_arm


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else "Puma560"
    robot, g = resolve_arm(name), arm_geometry(name)
    q = (
        np.deg2rad([float(v) for v in sys.argv[2].split(",")])
        if len(sys.argv) > 2
        else nominal_pose(robot)
    )
    out = sys.argv[3] if len(sys.argv) > 3 else f"{name}_capsules.png"
    frames = _fkine_frames(robot, q)
    w0, w1 = g.world(frames)
    fig, axes = plt.subplots(1, 2, figsize=(12, 6))
    for ax, (i, j) in zip(axes, [(0, 2), (1, 2)], strict=True):
        for link, tri in g.meshes.items():
            T = frames[link]
            v = tri.reshape(-1, 3) @ T[:3, :3].T + T[:3, 3]
            ax.plot(v[::3, i], v[::3, j], ",", color="0.3")
        for c in range(g.n_capsules):
            a, b, r = w0[c], w1[c], g.radius[c]
            d = np.array([b[i] - a[i], b[j] - a[j]])
            length = np.hypot(*d)
            n = np.array([-d[1], d[0]]) / length if length > 1e-9 else np.array([1.0, 0.0])
            for side in (-1, 1):  # the capsule's outline in this view
                ax.plot(
                    [a[i] + side * r * n[0], b[i] + side * r * n[0]],
                    [a[j] + side * r * n[1], b[j] + side * r * n[1]],
                    "r-",
                    lw=0.8,
                )
            for p in (a, b):
                ax.add_patch(plt.Circle((p[i], p[j]), r, fill=False, color="r", lw=0.8))
        ax.set_aspect("equal")
        ax.set_xlabel(f"{'xyz'[i]} (m)")
        ax.set_ylabel(f"{'xyz'[j]} (m)")
    fig.suptitle(f"{name}: link meshes (grey) and collision capsules (red), source {g.source}")
    fig.savefig(out, dpi=90)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
