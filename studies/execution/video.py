"""See a run move: MuJoCo's offscreen renderer, the planned tool path drawn, MP4 or GIF.

Frames (:func:`render_frames`) show the plant (the run's own MJCF model, its mismatch included)
at the simulated joints, with the planned tool-tip path as a red line and the reference tip as
a small blue sphere, from one fixed free camera (:func:`hybrid5.kinematics.mjcf.free_camera`). The
bodies are placed by :meth:`MujocoModel.state` from the simulated joints (the rigid robot: the
soft loop closures' gap, under a micrometre, is not drawn).

Rendering needs an OpenGL backend: without a display MuJoCo renders through EGL (``MUJOCO_GL=egl``,
set by :mod:`hybrid5.kinematics.mjcf`; Mesa's EGL and software rasteriser suffice), or through
OSMesa with ``MUJOCO_GL=osmesa``. :func:`gl_unavailable` says why none works, if so. MP4 goes
through the ffmpeg binary that the ``imageio-ffmpeg`` wheel ships; GIF through Pillow.
"""

from __future__ import annotations

import functools
import itertools
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hybrid5.kinematics import Design, InvalidInputError
from hybrid5.kinematics.files import atomic_path
from hybrid5.kinematics.mjcf import MujocoModel, free_camera

#: Video file suffixes and their writers.
VIDEO_SUFFIXES = (".mp4", ".gif")
#: Planned path: line width (pixels) and colour (RGBA); reference tip marker radius (m).
PATH_WIDTH, PATH_RGBA, MARKER_RADIUS = 3.0, (0.9, 0.1, 0.1, 1.0), 0.011
#: Reference tip marker colour (RGBA).
MARKER_RGBA = (0.1, 0.2, 0.9, 1.0)
#: Camera: distance over the path centre's distance from the base, and where it looks, as a
#: fraction of the way from the base to the path centre (frames the robot and its path).
CAMERA_DISTANCE, LOOKAT = 1.9, 0.5
#: Most segments of the drawn path (the samples are thinned to this many).
PATH_SEGMENTS = 120


@functools.cache
def gl_unavailable() -> str | None:
    """None when MuJoCo can render off screen here, else the reason (for a skip or an error)."""
    import mujoco

    try:
        m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='0.1'/></worldbody>"
                                           "</mujoco>")
        with mujoco.Renderer(m, 16, 16) as renderer:
            renderer.render()
    except Exception as err:  # any failure to bring up a GL context means: no backend
        return (f"MuJoCo cannot render off screen (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}): "
                f"{type(err).__name__}: {err}; install an EGL or OSMesa library (e.g. Debian's "
                f"libegl1 and libgl1-mesa-dri, or libosmesa6 with MUJOCO_GL=osmesa)")
    return None


@dataclass(frozen=True)
class VideoInfo:
    """A written video: its path, frame count, frame rate (Hz) and length (s)."""

    path: Path
    frames: int
    fps: float
    seconds: float


def video_times(result, *, fps: float = 30.0, slowdown: float = 10.0) -> np.ndarray:
    """Simulated times (s) of the frames: the whole run, ``slowdown`` times slower at ``fps``."""
    for key, value in (("fps", fps), ("slowdown", slowdown)):
        if not (np.isfinite(value) and value > 0):
            raise InvalidInputError(f"{key} = {value!r}: must be a finite number > 0")
    t = result.dataset["time"].values
    return np.arange(t[0], t[-1] + 1e-12, 1.0 / (fps * slowdown))


def render_frames(result, times, *, width: int = 640, height: int = 480,
                  azimuth: float = 150.0, elevation: float = -12.0) -> Iterator[np.ndarray]:
    """RGB frames (height, width, 3) uint8 of the run at simulated ``times`` (s).

    Raises
    ------
    InvalidInputError
        No offscreen OpenGL backend (:func:`gl_unavailable`), or a size that is not a positive
        even number of pixels.
    """
    import mujoco

    reason = gl_unavailable()
    if reason is not None:
        raise InvalidInputError(reason)
    for key, value in (("width", width), ("height", height)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 2 or value % 2:
            raise InvalidInputError(f"{key} = {value!r}: expected an even number of pixels >= 2")
    ds = result.dataset
    plant = MujocoModel(Design.from_toml(ds.attrs["plant"], source="the run's plant"))
    t = ds["time"].values
    moving = t <= ds.attrs["motion_end_s"] + 1e-12
    path = ds["tip_ref"].values[moving]
    path = path[np.unique(np.linspace(0, len(path) - 1, PATH_SEGMENTS + 1).round().astype(int))]
    times = np.clip(np.atleast_1d(np.asarray(times, dtype=float)), t[0], t[-1])
    q = np.column_stack([np.interp(times, t, ds["q"].values[:, j]) for j in range(5)])
    tip_ref = np.column_stack([np.interp(times, t, ds["tip_ref"].values[:, k]) for k in range(3)])
    qpos = plant.state(q, np.zeros_like(q)).qpos
    m = plant.model
    data = mujoco.MjData(m)
    centre = path.mean(axis=0)
    camera = free_camera(plant, centre, azimuth=azimuth, elevation=elevation,
                         distance=CAMERA_DISTANCE * float(np.linalg.norm(centre)))
    camera.lookat[:] = LOOKAT * centre
    with mujoco.Renderer(m, height, width, max_geom=2000) as renderer:
        for k in range(times.size):
            data.qpos[:] = qpos[k]
            mujoco.mj_forward(m, data)
            renderer.update_scene(data, camera)
            # shadows cost five times the rest of a frame in software rendering
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            _draw_path(renderer.scene, path, tip_ref[k])
            yield renderer.render().copy()


def _draw_path(scene, path: np.ndarray, marker: np.ndarray) -> None:
    """Append the path's tube segments and the marker to a ``mujoco.MjvScene``."""
    import mujoco

    rgba = np.array(PATH_RGBA, dtype=np.float32)
    for a, b in itertools.pairwise(path):
        if scene.ngeom >= scene.maxgeom:
            continue
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3), np.zeros(3),
                            np.zeros(9), rgba)
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_LINE, PATH_WIDTH, a, b)
        scene.ngeom += 1
    if scene.ngeom < scene.maxgeom:
        mujoco.mjv_initGeom(scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE,
                            np.full(3, MARKER_RADIUS), marker, np.eye(3).ravel(),
                            np.array(MARKER_RGBA, dtype=np.float32))
        scene.ngeom += 1


def write_video(result, path, *, fps: float = 30.0, slowdown: float = 10.0, width: int = 640,
                height: int = 480) -> VideoInfo:
    """Render the run (:func:`render_frames` at :func:`video_times`) into ``path``, atomically.

    ``.mp4`` (H.264, through imageio-ffmpeg's ffmpeg) or ``.gif`` (Pillow) by the suffix.
    """
    path = Path(path)
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise InvalidInputError(f"video {str(path)!r}: expected a name ending in "
                                f"{' or '.join(VIDEO_SUFFIXES)}")
    times = video_times(result, fps=fps, slowdown=slowdown)
    frames = render_frames(result, times, width=width, height=height)
    with atomic_path(path) as tmp:
        if path.suffix.lower() == ".gif":
            from PIL import Image

            images = [Image.fromarray(f) for f in frames]
            images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                           duration=round(1000.0 / fps), loop=0)
        else:
            import imageio_ffmpeg

            writer = imageio_ffmpeg.write_frames(str(tmp), (width, height), fps=fps,
                                                 macro_block_size=2, output_params=["-f", "mp4"],
                                                 ffmpeg_log_level="error")
            writer.send(None)  # start ffmpeg
            for frame in frames:
                writer.send(np.ascontiguousarray(frame))
            writer.close()
    return VideoInfo(path, int(times.size), float(fps), float(times.size / fps))
