"""A run as a 3D animation (``rotorlab animate``): the vehicle's arms, each rotor's disc and
thrust axis at the rotor's recorded tilt, the path flown so far and the reference path.

The view is the one of the ``path3d`` figure (``analysis.plots.plot_axes``: north, east,
altitude ``-z``, world NED). The vehicle is drawn at its recorded position and attitude
(quaternion, body to world), its rotors where ``geometry.rotor_frames`` puts them; on a
path much larger than the vehicle it is drawn enlarged, by the factor the title states.

Frame ``k`` shows simulated time ``t_0 + k speed / fps``, for every such time up to the
run's last sample: a run of ``T`` s gives ``floor(T fps / speed) + 1`` frames
(:func:`frame_times`), each the recorded sample nearest in time. GIF is written with
Pillow (which matplotlib brings), MP4 with ffmpeg when it is on PATH.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from .. import validation as V
from ..errors import ConfigError
from ..frames import quat_to_rotation
from ..geometry import rotor_frames
from ..progress import progress_bar
from .output import replacing
from .plots import PATH_LABELS, _plt, plot_axes

FORMATS = ("gif", "mp4")
"""Animation file formats, each also the file's suffix."""

DEFAULT_FPS = 20.0
"""Frames per second of the animation file."""

MAX_FRAMES = 10_000
"""Most frames an animation may have (a longer one is refused: raise ``speed``)."""

DISC_POINTS = 25
"""Points of each rotor's drawn disc (the first repeated last)."""

DISC_RADIUS = 0.45
"""A rotor disc's drawn radius, in arm lengths."""

VEHICLE_SHARE = 0.12
"""Smallest drawn arm length, as a share of the view's size (the vehicle is enlarged to
it)."""


def check_animation(fmt: str, speed: float, fps: float) -> tuple[str, float, float]:
    """``(fmt, speed, fps)`` checked: a format of ``FORMATS`` (``mp4`` only with ffmpeg),
    a positive ``speed`` (simulated seconds per second of animation) and ``fps``; a
    ``ConfigError`` naming the option otherwise."""
    fmt = V.choice("--format", "format", fmt, FORMATS)
    speed = V.real("--speed", "speed", speed, positive=True)
    fps = V.real("--fps", "fps", fps, positive=True)
    if fmt == "mp4":
        from matplotlib.animation import FFMpegWriter

        if not FFMpegWriter.isAvailable():
            raise ConfigError("--format", "format", "mp4 needs ffmpeg on PATH, which is "
                              "not there: install it (apt-get install ffmpeg) or use gif")
    return fmt, speed, fps


def frame_times(t0: float, t1: float, speed: float, fps: float) -> np.ndarray:
    """Simulated times of the frames of an animation of ``[t0, t1]`` (s): ``t0 + k speed /
    fps`` for ``k = 0 .. floor((t1 - t0) fps / speed)`` (a relative 1e-9 of slack, so that a
    duration that is a whole number of frames gets its last frame)."""
    n = int(math.floor((t1 - t0) * fps / speed * (1.0 + 1e-9))) + 1
    if n > MAX_FRAMES:
        raise ConfigError("--speed", "speed", f"{t1 - t0:g} s at speed {speed:g} and "
                          f"{fps:g} frames/s makes {n} frames, more than {MAX_FRAMES}: "
                          "raise --speed or lower --fps")
    return t0 + np.arange(n) * (speed / fps)


def vehicle_lines(geometry: Any, position: np.ndarray, quaternion: np.ndarray,
                  tilt: np.ndarray, scale: float = 1.0) -> dict[str, np.ndarray]:
    """World NED points (m) of the vehicle drawn at ``position`` (world NED, m),
    ``quaternion`` (``[w, x, y, z]``, body to world) and rotor ``tilt`` (4 angles, rad):
    ``arms`` ``(4, 2, 3)`` from the centre to each hub, ``discs`` ``(4, DISC_POINTS, 3)``
    each rotor's disc (radius ``DISC_RADIUS`` arm lengths, in the plane normal to its
    axis), ``thrust`` ``(4, 2, 3)`` from each hub one arm length along its thrust
    direction (``-z`` of the rotor frame). ``scale`` enlarges the vehicle about its
    centre."""
    hubs, frames = rotor_frames(geometry, tilt)
    R = quat_to_rotation(*np.asarray(quaternion, dtype=np.float64))
    p = np.asarray(position, dtype=np.float64)
    arm = geometry.arm_length
    ang = np.linspace(0.0, 2.0 * math.pi, DISC_POINTS)
    circle = DISC_RADIUS * arm * np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)])

    def world(body: np.ndarray) -> np.ndarray:   # body points (..., 3) -> world NED
        return p + scale * body @ R.T

    zero = np.zeros(3)
    arms = np.stack([[zero, h] for h in hubs])
    discs = np.stack([(h[:, None] + F @ circle).T for h, F in zip(hubs, frames)])
    thrust = np.stack([[h, h - arm * F[:, 2]] for h, F in zip(hubs, frames)])
    return {"arms": world(arms), "discs": world(discs), "thrust": world(thrust)}


def _write_atomically(fig: Any, draw: Any, n_frames: int, path: str, writer: Any,
                      dpi: float, progress: bool | None) -> None:
    # frame by frame through the writer (one draw per frame; FuncAnimation.save draws
    # each twice), into a temporary file that then takes the file's place
    with replacing(path, "the animation") as tmp, \
            progress_bar(n_frames, "animate", "frame", progress) as show, \
            writer.saving(fig, tmp, dpi):
        for k in range(n_frames):
            draw(k)
            writer.grab_frame()
            if show is not None:
                show(k + 1)


def animate_result(result: Any, path: str, *, speed: float = 1.0, fps: float = DEFAULT_FPS,
                   dpi: float = 80.0, progress: bool | None = None) -> int:
    """Write the animation of ``result`` (a ``SimResult``) to ``path``; the format is its
    suffix (``.gif`` or ``.mp4``). ``speed``: simulated seconds per second of animation;
    ``fps``: frames per second. Returns the number of frames (:func:`frame_times`)."""
    fmt = os.path.splitext(path)[1].lstrip(".").lower()
    fmt, speed, fps = check_animation(fmt, speed, fps)
    plt = _plt()
    from matplotlib.animation import FFMpegWriter, PillowWriter

    t = result.t
    times = frame_times(float(t[0]), float(t[-1]), speed, fps)
    # the recorded sample nearest to each frame's time (samples are evenly spaced but for
    # a failed run's last); a run of one sample gives one frame of it
    idx = np.rint(np.interp(times, t, np.arange(len(t)))).astype(np.int64)

    geometry = result.scenario.vehicle.geometry
    pos, quat, tilt = result.position, result.quaternion, result.tilt
    ref = result.position_ref
    pts = np.concatenate([pos, ref])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = float(max(np.max(hi - lo), 4.0 * geometry.arm_length))
    scale = max(1.0, VEHICLE_SHARE * span / geometry.arm_length)
    half = 0.5 * span + 1.5 * scale * geometry.arm_length
    centre = 0.5 * (lo + hi)

    fig = plt.figure(figsize=(6.0, 5.0))
    ax = fig.add_subplot(projection="3d")
    cx, cy, cz = plot_axes(centre)
    ax.set_xlim(cx - half, cx + half)
    ax.set_ylim(cy - half, cy + half)
    ax.set_zlim(cz - half, cz + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    for setter, label in zip((ax.set_xlabel, ax.set_ylabel, ax.set_zlabel), PATH_LABELS):
        setter(label)
    enlarged = f", vehicle drawn x{scale:.3g}" if scale > 1.0 else ""
    ax.set_title(f"{result.scenario.name}: {speed:g}x{enlarged}", fontsize=10)
    ax.plot(*plot_axes(ref), "--", color="tab:orange", lw=1.0, label="reference")
    trail, = ax.plot([], [], [], color="tab:blue", lw=1.0, label="path")
    target, = ax.plot([], [], [], "x", color="tab:orange", ms=7, label="reference now")
    arm_lines = [ax.plot([], [], [], color="k", lw=2.0)[0] for _ in range(4)]
    colours = ("tab:red", "tab:green", "tab:purple", "tab:cyan")
    discs = [ax.plot([], [], [], color=c, lw=1.5)[0] for c in colours]
    thrusts = [ax.plot([], [], [], color=c, lw=1.0, ls=":")[0] for c in colours]
    clock = ax.text2D(0.02, 0.95, "", transform=ax.transAxes, fontsize=9)
    ax.legend(loc="upper right", fontsize=8)

    def draw(k: int) -> list[Any]:
        i = int(idx[k])
        shape = vehicle_lines(geometry, pos[i], quat[i], tilt[i], scale)
        trail.set_data_3d(*plot_axes(pos[:i + 1]))
        target.set_data_3d(*plot_axes(ref[i:i + 1]))
        for line, seg in zip(arm_lines, shape["arms"]):
            line.set_data_3d(*plot_axes(seg))
        for line, seg in zip(discs, shape["discs"]):
            line.set_data_3d(*plot_axes(seg))
        for line, seg in zip(thrusts, shape["thrust"]):
            line.set_data_3d(*plot_axes(seg))
        # every frame differs (GIF writers merge identical frames)
        clock.set_text(f"t = {times[k]:.2f} s (frame {k + 1}/{len(times)})")
        return [trail, target, *arm_lines, *discs, *thrusts, clock]

    writer = PillowWriter(fps=fps) if fmt == "gif" else FFMpegWriter(fps=fps)
    try:
        _write_atomically(fig, draw, len(times), path, writer, dpi, progress)
    finally:
        plt.close(fig)
    return len(times)


def animate(out_dir: str, format: str = "gif", *, speed: float = 1.0,
            fps: float = DEFAULT_FPS, progress: bool | None = None) -> str:
    """Animate the run whose files are in ``out_dir`` (``rotorlab run ... --out
    OUT_DIR``) into ``OUT_DIR/animation.gif`` (or ``.mp4``); returns the file's path.

    ``speed``: simulated seconds per second of animation (2: twice as fast as flown);
    ``fps``: frames per second; ``progress``: a progress bar on stderr (default: when
    stderr is a terminal). A folder that is not a run's output, an unknown format, a
    ``speed`` or ``fps`` that is not positive, or ``mp4`` without ffmpeg raises
    ``ConfigError``, before anything is drawn."""
    from .rundir import check_run_dir, load_run

    check_run_dir(out_dir)
    check_animation(format, speed, fps)
    path = os.path.join(out_dir, f"animation.{format}")
    animate_result(load_run(out_dir), path, speed=speed, fps=fps, progress=progress)
    return path
