"""``rotorlab animate`` and ``rotorlab.animate``: the number of frames is what the run's
duration, ``--speed`` and ``--fps`` imply, the GIF opens with Pillow with that many frames,
each rotor is drawn at the tilt recorded for it (checked against the analytic rotation of
docs/conventions.md and against the plant's own effectiveness matrix), and bad input is
one line naming the option or file, exit code 2, the same ``ConfigError`` from Python.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import rotorlab as rl
from rotorlab import geometry
from rotorlab.analysis import animate as A
from rotorlab.frames import euler_to_rotation
from cli_call import call

DURATION = 0.5   # s of simulated flight: short, so that each file is drawn in seconds


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])




@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tilt-rotor run's output folder (tilts move: the LQR tilts the rotors to hold the
    commanded attitude)."""
    out = tmp_path_factory.mktemp("anim") / "run"
    res = rl.simulate(rl.load_scenario("tilt-stabilize"), duration=DURATION, progress=False)
    res.write(str(out), plots=False)
    return out


# ----------------------------------------------------------------------------- geometry


@pytest.mark.parametrize("layout", sorted(geometry.LAYOUTS))
def test_rotor_frames_are_the_analytic_rotation(layout):
    g = geometry.layout_geometry(layout, 0.3)
    alpha = np.array([0.4, -0.25, 0.0, 1.0])
    hubs, frames = geometry.rotor_frames(g, alpha)
    for i, a in enumerate(g.arm_angles):
        np.testing.assert_allclose(hubs[i], [0.3 * math.cos(a), 0.3 * math.sin(a), 0.0],
                                   atol=1e-15)
        # docs/conventions.md: thrust along Rz(a_i) [0, sin(alpha_i), -cos(alpha_i)]
        np.testing.assert_allclose(
            -frames[i][:, 2], _rz(a) @ [0.0, math.sin(alpha[i]), -math.cos(alpha[i])],
            atol=1e-15)
        np.testing.assert_allclose(frames[i][:, 0], _rz(a) @ [1.0, 0.0, 0.0], atol=1e-15)
        np.testing.assert_allclose(frames[i].T @ frames[i], np.eye(3), atol=1e-15)


def test_rotor_frames_thrust_is_the_plants_force_direction():
    sc = rl.load_scenario("tilt-stabilize")
    alpha = np.array([0.4, -0.25, 0.0, 1.0])
    _, frames = geometry.rotor_frames(sc.vehicle.geometry, alpha)
    A4 = geometry.tilt_effectiveness(sc.params, alpha)   # wrench per n^2 of the plant
    for i in range(4):
        np.testing.assert_allclose(-frames[i][:, 2], A4[:3, i] / sc.vehicle.k_f,
                                   atol=1e-12)


def test_each_rotor_is_drawn_at_its_recorded_tilt_and_the_recorded_attitude(run_dir):
    from rotorlab.analysis.rundir import load_run

    res = load_run(run_dir)
    tilt = res.tilt
    assert np.ptp(tilt, axis=0).max() > 0.01, "the run should move its tilts"
    g = res.scenario.vehicle.geometry
    for i in (0, len(res.t) // 3, len(res.t) - 1):
        lines = A.vehicle_lines(g, res.position[i], res.quaternion[i], tilt[i], scale=2.0)
        R = euler_to_rotation(*res.euler[i])           # from the Euler angles, not q
        for r, a in enumerate(g.arm_angles):
            hub0, hub1 = lines["thrust"][r]
            want = R @ _rz(a) @ [0.0, math.sin(tilt[i, r]), -math.cos(tilt[i, r])]
            np.testing.assert_allclose((hub1 - hub0) / (2.0 * g.arm_length), want,
                                       atol=1e-9)
            centre, hub = lines["arms"][r]
            np.testing.assert_allclose(centre, res.position[i], atol=1e-12)
            np.testing.assert_allclose(hub, res.position[i] + 2.0 * R @ _rz(a) @
                                       [g.arm_length, 0.0, 0.0], atol=1e-9)
            disc = lines["discs"][r] - hub
            # the disc lies in the plane normal to the rotor axis, at its radius
            np.testing.assert_allclose(disc @ want, 0.0, atol=1e-9)
            np.testing.assert_allclose(np.linalg.norm(disc, axis=1),
                                       2.0 * A.DISC_RADIUS * g.arm_length, rtol=1e-9)


# ----------------------------------------------------------------------------- frames


@pytest.mark.parametrize("t1, speed, fps, n", [(1.0, 1.0, 20.0, 21), (3.0, 2.0, 20.0, 31),
                                               (0.999, 1.0, 20.0, 20), (0.5, 0.5, 10.0, 11),
                                               (0.0, 1.0, 20.0, 1)])
def test_frame_times_follow_duration_speed_and_fps(t1, speed, fps, n):
    times = A.frame_times(0.0, t1, speed, fps)
    assert len(times) == n == math.floor(t1 * fps / speed + 1e-9) + 1
    np.testing.assert_allclose(np.diff(times), speed / fps)
    assert times[-1] <= t1 + 1e-12


def test_cli_writes_a_gif_with_the_frames_duration_speed_and_fps_imply(run_dir, capsys):
    rc, out, err = call(capsys, "animate", str(run_dir), "--speed", "0.5", "--fps", "10")
    assert (rc, err) == (0, "")
    path = run_dir / "animation.gif"
    assert out.strip() == str(path)
    n = math.floor(DURATION * 10 / 0.5) + 1          # 11
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == n
        assert im.info["duration"] == 100            # ms: 1 / fps
        im.seek(n - 1)
        rgb = np.asarray(im.convert("RGB")).reshape(-1, 3)
        assert len(np.unique(rgb, axis=0)) > 10   # a drawing, not a blank
    assert not [p for p in os.listdir(run_dir) if p.startswith(".")]   # no temporary left
    # a folder with an animation in it is still a run's folder: a run may replace it
    from rotorlab.analysis.output import check_out_dir

    assert check_out_dir(str(run_dir)) == os.path.realpath(run_dir)


def test_python_api_returns_the_path_and_result_animate_the_frame_count(run_dir, tmp_path):
    path = rl.animate(str(run_dir), speed=1.0, fps=8.0, progress=False)
    assert path == os.path.join(str(run_dir), "animation.gif")
    with Image.open(path) as im:
        assert im.n_frames == math.floor(DURATION * 8) + 1
    from rotorlab.analysis.rundir import load_run

    n = load_run(run_dir).animate(str(tmp_path / "a.gif"), speed=2.0, fps=10.0)
    with Image.open(tmp_path / "a.gif") as im:
        assert n == im.n_frames == math.floor(DURATION * 10 / 2) + 1


def test_a_run_into_an_animated_folder_replaces_the_animation(run_dir, capsys, tmp_path):
    out = tmp_path / "again"
    rl.simulate(rl.load_scenario("smc-attitude"), duration=0.2, progress=False).write(
        str(out), plots=False)
    assert call(capsys, "animate", str(out), "--fps", "5")[0] == 0
    assert (out / "animation.gif").exists()
    rc, _, err = call(capsys, "run", "smc-attitude", "--duration", "0.1", "--no-plots",
                      "--out", str(out))
    assert rc == 0, err
    assert not (out / "animation.gif").exists()   # it showed the old run


def test_a_failed_run_is_animated_up_to_its_failure(tmp_path, capsys):
    out = tmp_path / "flip"
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--duration", "1", "--no-plots",
                      "--set", "limits.flip_deg=5", "--out", str(out))
    assert rc == 3, err
    from rotorlab.analysis.rundir import load_run

    t_end = float(load_run(out).t[-1])                # the failing step's time
    assert 0.0 < t_end < 1.0
    assert call(capsys, "animate", str(out))[0] == 0
    with Image.open(out / "animation.gif") as im:
        assert im.n_frames == math.floor(t_end * 20.0 + 1e-9) + 1


def _ffmpeg() -> bool:
    from matplotlib.animation import FFMpegWriter

    return bool(FFMpegWriter.isAvailable())


@pytest.mark.skipif(not _ffmpeg(), reason="ffmpeg is not on PATH")
def test_mp4_with_ffmpeg(run_dir, capsys):
    rc, out, err = call(capsys, "animate", str(run_dir), "--format", "mp4", "--fps", "10")
    assert rc == 0, err
    path = run_dir / "animation.mp4"
    data = path.read_bytes()
    assert data[4:8] == b"ftyp" and len(data) > 1000
    if shutil.which("ffprobe"):   # ffmpeg's package brings it: count the frames
        frames = subprocess.run(
            ["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
             "-show_entries", "stream=nb_read_frames", "-of", "csv=p=0", str(path)],
            capture_output=True, text=True, check=True).stdout.strip()
        assert int(frames) == math.floor(DURATION * 10) + 1


# ----------------------------------------------------------------------------- bad input


def _one_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("rotorlab: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("argv, words", [
    (["--format", "avi"], ["--format", "format", "avi"]),
    (["--speed", "0"], ["--speed", "speed", "positive"]),
    (["--speed", "-2"], ["--speed", "speed", "positive"]),
    (["--speed", "nan"], ["--speed", "speed"]),
    (["--fps", "0"], ["--fps", "fps", "positive"]),
    (["--speed", "0.0001"], ["--speed", "frames"]),
])
def test_bad_options_are_one_line_and_exit_2(run_dir, capsys, argv, words):
    rc, out, err = call(capsys, "animate", str(run_dir), *argv)
    line = _one_line(err)
    assert rc == 2 and out == ""
    for w in words:
        assert w in line, line


def test_a_folder_that_is_not_a_run_is_one_line_and_exit_2(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    (tmp_path / "file").write_text("x")
    half = tmp_path / "half"
    half.mkdir()
    (half / "metrics.json").write_text("{}")
    (half / "scenario.toml").write_text("")
    cases = [(tmp_path / "missing", "no such folder"), (tmp_path / "file", "is a file"),
             (tmp_path / "empty", "metrics.json: missing"),
             (half, "trajectory.csv: missing")]
    for folder, words in cases:
        rc, out, err = call(capsys, "animate", str(folder))
        line = _one_line(err)
        assert rc == 2 and str(folder) in line and words in line, line
        with pytest.raises(rl.ConfigError) as e:
            rl.animate(str(folder))
        assert str(e.value) in line


def test_mp4_without_ffmpeg_is_one_line_and_exit_2(run_dir, capsys, monkeypatch):
    from matplotlib.animation import FFMpegWriter

    monkeypatch.setattr(FFMpegWriter, "isAvailable", classmethod(lambda cls: False))
    (run_dir / "animation.mp4").unlink(missing_ok=True)   # from the test with ffmpeg
    rc, _, err = call(capsys, "animate", str(run_dir), "--format", "mp4")
    line = _one_line(err)
    assert rc == 2 and "--format" in line and "ffmpeg" in line
    with pytest.raises(rl.ConfigError, match="ffmpeg"):
        rl.animate(str(run_dir), "mp4")
    assert not (run_dir / "animation.mp4").exists()


def test_a_truncated_trajectory_is_one_line_naming_the_file(tmp_path, capsys, run_dir):
    bad = tmp_path / "bad"
    bad.mkdir()
    for name in ("metrics.json", "scenario.toml"):
        (bad / name).write_bytes((run_dir / name).read_bytes())
    (bad / "trajectory.csv").write_text("t,x,y\n0,1,2\n")
    rc, _, err = call(capsys, "animate", str(bad))
    line = _one_line(err)
    assert rc == 2 and "trajectory.csv" in line and "column missing" in line
