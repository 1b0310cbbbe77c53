"""Your own controller in the loop: a Python callable at the control rate, the compiled plant
in between. Checked against the compiled LQR it rewrites, alone and in a batch, and against
the command semantics it promises (clipping, non-finite commands, shapes, reset)."""

from __future__ import annotations


import numpy as np
import pytest

import rotorlab as rl
from rotorlab import layout as L
from rotorlab.control.numpy_lqr import NumpyLQR
from rotorlab.sim.external import command_rows

PAPER2 = rl.load_preset("paper2-izz0571")


def _common(**kw):
    base = dict(duration=3.0, dt=1e-3, initial=rl.Initial(position=(0.3, -0.2, 0.1)))
    base.update(kw)
    return base


REF = rl.Setpoint(position=(1.0, 0.5, -1.5), attitude=(0.1, -0.05, 0.3))


def test_numpy_lqr_through_the_callable_path_equals_the_compiled_lqr():
    compiled = rl.simulate(PAPER2, rl.LQRConfig(), REF, **_common())
    mine = NumpyLQR(PAPER2)
    own = rl.simulate(PAPER2, mine, REF, **_common())
    assert compiled.ok and own.ok
    assert mine.calls == 3000                      # once per control period, 1 kHz, 3 s
    np.testing.assert_allclose(own.x, compiled.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(own.u, compiled.u, rtol=0, atol=1e-9)   # rad/s and rad
    assert own.scenario.controller_kind == "external"


def test_numpy_lqr_in_a_batch_equals_the_compiled_lqr_per_vehicle_at_100_hz():
    rng = np.random.default_rng(4)
    sc = rl.Scenario(vehicle=PAPER2, controller=rl.LQRConfig(), reference=REF,
                     **_common(duration=2.0, control_rate=100.0))
    R = rl.random_targets(sc, 5, rng, position_spread=1.0, attitude_spread=0.1)
    compiled = rl.simulate_batch(sc, references=R, record="full")
    mine = NumpyLQR(PAPER2)
    own = rl.simulate_batch(sc, references=R, controller=mine, record="full")
    assert mine.calls == 200                       # one call per update for the whole batch
    assert np.all(compiled.ok) and np.all(own.ok)
    np.testing.assert_allclose(own.x, compiled.x, rtol=0, atol=1e-12)
    # each vehicle of the callable batch equals its own callable run alone (to rounding:
    # numpy's matrix products sum in another order for a stack of vehicles than for one)
    alone = rl.simulate(sc, NumpyLQR(PAPER2),
                        rl.Setpoint(position=tuple(R[2, 0:3]), attitude=tuple(R[2, 3:6])))
    np.testing.assert_allclose(own.x[2], alone.x, rtol=0, atol=1e-12)


def test_actuator_commands_are_held_and_clipped_to_the_vehicle_limits():
    v = rl.load_preset("paper1")
    n_max = v.rotor_speed_max
    calls = []

    def spin(t, obs):
        calls.append(t)
        return rl.Actuators(rotor_speed=np.full(4, 2.0 * n_max))   # asks too much

    res = rl.simulate(v, spin, rl.Setpoint(), duration=0.05, dt=1e-3, control_rate=100.0)
    np.testing.assert_allclose(calls, [0.0, 0.01, 0.02, 0.03, 0.04])
    np.testing.assert_array_equal(res.rotor_speed_cmd, n_max)        # clipped
    assert res.diagnostic("alloc_flags").max() > 0                   # and flagged
    # free fall is not what full thrust does: the vehicle climbs (NED: z decreases)
    assert res.position[-1, 2] < 0.0


def test_a_nonfinite_command_fails_its_own_vehicle_only():
    sc = rl.Scenario(vehicle=PAPER2, controller=rl.LQRConfig(), reference=REF,
                     duration=0.5)
    hover = PAPER2.hover_rotor_speed

    def ctrl(t, obs):
        n = np.full((3, 4), hover)
        n[1] = np.nan
        return rl.Actuators(rotor_speed=n)

    out = rl.simulate_batch(sc, 3, controller=ctrl, record="full")
    assert [s.label for s in out.statuses()] == ["ok", "nonfinite", "ok"]
    assert np.all(np.isfinite(out.final_state[[0, 2]]))
    np.testing.assert_array_equal(out.final_state[0], out.final_state[2])


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan])
def test_an_infinite_command_fails_as_nonfinite_rather_than_being_clipped(bad):
    # an infinite rotor speed was clipped to rotor_speed_max and the run reported "ok"
    hover = PAPER2.hover_rotor_speed
    for cmd in (rl.Actuators(rotor_speed=[hover, hover, bad, hover]),
                rl.Actuators(rotor_speed=[hover] * 4, tilt=[0.0, bad, 0.0, 0.0]),
                np.array([hover] * 4 + [0.0, 0.0, 0.0, bad])):
        res = rl.simulate(PAPER2, lambda t, obs, cmd=cmd: cmd, REF, duration=0.1,
                          control_rate=100.0)
        assert res.status is rl.Status.NONFINITE, (cmd, res.status)


@pytest.mark.parametrize("cmd, single, match", [
    (np.zeros(7), True, r"\(8,\)"),
    (np.zeros((2, 8)), True, r"\(8,\)"),
    (rl.Wrench(force=np.zeros(2), moment=np.zeros(3)), True, "Wrench.force"),
    (rl.Actuators(rotor_speed=np.zeros((4, 4))), False, r"\(3, 4\)"),
    ("hover please", True, "Actuators"),
    (None, True, "NoneType"),
    # not numbers: numpy would read "1" as 1, True as 1, 1 + 2j as 1 and None as NaN
    (np.full(8, "300"), True, "real numbers"),
    (np.ones(8, dtype=bool), True, "real numbers"),
    (np.full(8, 300 + 1j), True, "real numbers"),
    (np.array([None] * 8), True, "real numbers"),
    ([[300.0] * 4, [0.0] * 3], True, "real numbers"),
    (rl.Actuators(rotor_speed="abcd"), True, "Actuators.rotor_speed: must hold real numbers"),
    (rl.Wrench(force=[0.0, 0.0, 1j], moment=np.zeros(3)), True, "Wrench.force: must hold"),
])
def test_a_command_of_the_wrong_shape_or_type_is_one_clear_value_error(cmd, single, match):
    with pytest.raises(ValueError, match=match):
        command_rows(cmd, 1 if single else 3, single)


def test_a_bad_command_from_an_entry_point_is_bad_input_exit_2_not_an_internal_error(
        tmp_path, capsys, monkeypatch):
    # it was "rotorlab: internal error: ValueError: ... (please report this ...)", exit 1
    from rotorlab.cli import main

    (tmp_path / "bad_ctl.py").write_text("def ctl(t, obs):\n    return 'hover'\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    sc = tmp_path / "s.toml"
    sc.write_text('name = "s"\nvehicle = "paper2"\nduration = 0.1\n'
                  '[controller]\ntype = "external"\nentry_point = "bad_ctl:ctl"\n'
                  '[reference]\ntype = "setpoint"\n')
    assert main(["run", str(sc), "--no-plots", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error" not in err, err
    assert err.startswith("rotorlab: controller command: type: return rotorlab.Actuators"), err


def test_reset_is_called_before_each_run_and_state_lives_in_the_object():
    class Counting:
        def __init__(self):
            self.resets = 0
            self.n = 0

        def reset(self):
            self.resets += 1
            self.n = 0

        def __call__(self, t, obs):
            self.n += 1
            return np.concatenate([np.full(4, PAPER2.hover_rotor_speed), np.zeros(4)])

    c = Counting()
    for _ in range(2):
        rl.simulate(PAPER2, c, rl.Setpoint(), duration=0.1, control_rate=100.0)
    assert c.resets == 2 and c.n == 10


def test_a_scenario_file_names_its_controller_by_entry_point(tmp_path, capsys, monkeypatch):
    mod = tmp_path / "my_hover.py"
    mod.write_text("import numpy as np\n"
                   "def hover(t, obs):\n"
                   f"    return np.concatenate([np.full(4, {PAPER2.hover_rotor_speed!r}), "
                   "np.zeros(4)])\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    scen = tmp_path / "s.toml"
    scen.write_text('name = "own"\nvehicle = "paper2-izz0571"\nduration = 0.2\n'
                    '[controller]\ntype = "external"\nentry_point = "my_hover:hover"\n')
    from rotorlab import cli
    rc = cli.main(["run", str(scen), "--out", str(tmp_path / "o"), "--no-plots"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    x = np.loadtxt(tmp_path / "o" / "trajectory.csv", delimiter=",", skiprows=1)
    assert np.abs(x[:, 1:4]).max() < 1e-9          # hover held at the origin
    scen.write_text(scen.read_text().replace("my_hover:hover", "my_hover:nothing"))
    rc = cli.main(["run", str(scen), "--out", str(tmp_path / "p"), "--no-plots"])
    _, err = capsys.readouterr()
    assert rc == 2 and err.count("\n") == 1 and "controller.entry_point" in err


def test_observation_matches_the_recorded_state_and_reference():
    seen = {}

    def look(t, obs):
        if t == 0.0:
            seen["obs"] = obs
        return rl.Wrench(force=(0.0, 0.0, -PAPER2.mass * PAPER2.g), moment=(0.0, 0.0, 0.0))

    res = rl.simulate(PAPER2, look, REF, duration=0.05, initial=rl.Initial(
        position=(1.0, 2.0, 3.0), attitude=(0.1, 0.2, 0.3)))
    obs = seen["obs"]
    np.testing.assert_array_equal(obs.position, res.position[0])
    np.testing.assert_array_equal(obs.quaternion, res.quaternion[0])
    np.testing.assert_allclose(obs.euler, (0.1, 0.2, 0.3), atol=1e-15)
    np.testing.assert_array_equal(obs.reference.position, res.position_ref[0])
    np.testing.assert_array_equal(obs.reference.euler, np.array(REF.attitude))
    assert obs.live and obs.rotor_speed.shape == (L.NROTORS,)
