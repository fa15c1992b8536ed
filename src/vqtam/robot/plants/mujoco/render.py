"""Offscreen rendering of MuJoCo runs to GIF (PIL) or MP4 (imageio, if installed).

MuJoCo renders offscreen through EGL (``MUJOCO_GL=egl``, Debian's ``libegl1`` and Mesa) or
OSMesa (``MUJOCO_GL=osmesa``, ``libosmesa6``). :mod:`vqtam.robot.plants.mujoco` sets
``MUJOCO_GL=egl``
when it is unset and there is no display, before ``mujoco`` is first imported; where no
offscreen GL works, :func:`render_frames` raises :class:`RenderUnavailable` whose message is
one line saying what to install. The matplotlib figures of :mod:`vqtam.robot.figures.states` never
need it.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ....io import atomic_open, check_output_path

__all__ = [
    "RenderUnavailable",
    "check_video_path",
    "render_frames",
    "render_run",
    "save_animation",
]

_INSTALL = (
    "offscreen rendering needs an OpenGL without a display: apt-get install libegl1 "
    "libgl1-mesa-dri and set MUJOCO_GL=egl, or apt-get install libosmesa6 and set "
    "MUJOCO_GL=osmesa"
)


class RenderUnavailable(RuntimeError):
    """No offscreen OpenGL context could be made (the message says what to install)."""


def render_frames(
    model: Any,
    qpos,
    *,
    width: int = 480,
    height: int = 360,
    lookat=(0.35, 0.0, 0.6),
    distance: float = 2.4,
    azimuth: float = 140.0,
    elevation: float = -20.0,
) -> list[np.ndarray]:
    """Images of ``model`` at each row of ``qpos``.

    Parameters
    ----------
    model : mujoco.MjModel
    qpos : array_like, shape (n_frames, nq)
        Joint positions, radians.
    width, height : int
        Pixels.
    lookat, distance, azimuth, elevation
        The free camera: target point (m), distance (m), angles (deg).

    Returns
    -------
    list of ndarray, shape (height, width, 3), uint8

    Raises
    ------
    RenderUnavailable
        No offscreen GL (one line: what to install).
    """
    import mujoco

    q = np.atleast_2d(np.asarray(qpos, dtype=float))
    if q.shape[1] != model.nq:
        raise ValueError(f"qpos must have {model.nq} columns, got an array of shape {q.shape}")
    try:
        renderer = mujoco.Renderer(model, int(height), int(width))
    except Exception as exc:  # no GL library, no EGL device, no display
        backend = os.environ.get("MUJOCO_GL", "glfw")
        raise RenderUnavailable(
            f"{_INSTALL} (MUJOCO_GL={backend}: {type(exc).__name__})"
        ) from None
    cam = mujoco.MjvCamera()
    cam.lookat[:] = lookat
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    data = mujoco.MjData(model)
    frames = []
    try:
        for row in q:
            data.qpos[:] = row
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=cam)
            frames.append(renderer.render().copy())
    finally:
        renderer.close()
    return frames


def check_video_path(path) -> Path:
    """Check, before the run, that a video can be written at ``path`` (ValueError if not):
    a ``.gif`` or ``.mp4`` (with imageio) that is not a device or folder, in an existing
    folder this process may write."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"--video must end in .gif or .mp4, got {str(path)!r}")
    if suffix == ".mp4" and importlib.util.find_spec("imageio") is None:
        raise ValueError("--video .mp4 needs imageio with ffmpeg: pip install 'imageio[ffmpeg]'")
    folder = path.parent
    if not folder.is_dir():
        raise ValueError(f"--video {path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"--video {path}: the folder {folder} cannot be written")
    check_output_path(path, what="--video")
    return path


def save_animation(frames, path, fps: float = 25.0) -> Path:
    """Write ``frames`` to ``path``: ``.gif`` (PIL) or ``.mp4`` (needs ``imageio[ffmpeg]``).

    Written to a temporary file, then renamed. Returns the path.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"animation path must end in .gif or .mp4, got {str(path)!r}")
    if not frames:
        raise ValueError("no frames to write")
    check_output_path(path, what="video")
    if suffix == ".gif":
        from PIL import Image

        images = [Image.fromarray(np.asarray(f)) for f in frames]
        with atomic_open(path, "wb") as fh:  # temporary file + rename, no link followed
            images[0].save(
                fh,
                format="GIF",
                save_all=True,
                append_images=images[1:],
                duration=round(1000.0 / fps),  # PIL wants milliseconds
                loop=0,
            )
        return path
    try:  # optional, in no extra: only .mp4 needs it
        imageio = importlib.import_module("imageio.v2")
    except ImportError:
        raise ValueError(
            "writing .mp4 needs imageio with ffmpeg: pip install 'imageio[ffmpeg]' "
            "(or write a .gif)"
        ) from None
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.{os.getpid()}.", suffix=".mp4", dir=path.parent
    )
    os.close(fd)  # a fresh file of ours (O_EXCL), which imageio writes by name
    try:
        imageio.mimwrite(tmp, list(frames), fps=fps)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path


def render_run(plant: Any, path, fps: float = 25.0, **camera: Any) -> Path:
    """Render a :class:`~vqtam.robot.plants.mujoco.MujocoPlant` run made with ``record=True``.

    One frame every 1 / ``fps`` simulated seconds of :attr:`trace`.
    """
    if not plant.trace:
        raise ValueError("the plant recorded no motion: build it with record=True and run it")
    trace = np.vstack(plant.trace)
    step = max(1, round(1.0 / (fps * plant.dt)))
    frames = render_frames(plant.model, trace[::step], **camera)
    return save_animation(frames, path, fps)
