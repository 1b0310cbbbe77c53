"""Every registered plug-in, whatever it is: the tests iterate the registries
(``CONTROLLERS``, ``REFERENCES``, ``DISTURBANCES``), so a new member is covered as soon as it
registers, and a member without an entry in ``INSTANCES`` fails
``test_every_registered_plugin_has_instances_here`` instead of going untested.

* configs round-trip through their TOML tables (``config.to_table`` / ``config.from_table``,
  and through the text ``scenario.to_toml`` writes) to equal objects;
* every reference, and every disturbance, flies bit-identical trajectories alone and in a
  batch of three (``simulate_batch(..., record="full")``) under LQR on paper 2's vehicle,
  and a disturbance acts only on the vehicles that have it;
* every controller refuses the vehicles it does not fly with one line, from Python and
  from the command line (exit code 2, one line on stderr), and accepts the ones it does;
* every controller names its ``layout.NAUX`` diagnostics.

Nothing is registered here: a new plug-in changes the kernel key and compiles the closed
loop anew (``tests/test_extending.py`` does that in a subprocess). The runs are 0.3 s long,
cheap with the kernels already compiled for rotorlab's own plug-ins.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import rotorlab as rl
from rotorlab import cli
from rotorlab import config as cfg
from rotorlab import layout as L
from rotorlab.control.base import VEHICLE_KINDS, vehicle_kind
from rotorlab.scenarios.scenario import to_toml

# ----------------------------------------------------------------------------- instances

INSTANCES: dict[str, dict[str, list[Any]]] = {
    "controller": {
        "lqr": [rl.LQRConfig(),
                rl.LQRConfig(q_position=(50.0, 10.0, 50.0, 10.0, 80.0, 12.0),
                             r_attitude=(2.0, 2.0, 0.5), feedforward=True)],
        "lqi": [rl.LQIConfig(),
                rl.LQIConfig(q_integral=(50.0, 60.0, 70.0, 5.0), integral_limit=0.5,
                             r_attitude=(2.0, 2.0, 0.5), feedforward=True)],
        "smc": [rl.SMCConfig(),
                rl.SMCConfig(mode="position", attitude=rl.SMCGains(6.0, 0.5, 2.5),
                             boundary_layer=0.05, max_tilt=math.radians(25.0))],
        "pid": [rl.PIDConfig(),
                rl.PIDConfig(kp_position=(1.2, 0.8), ki_rate=(0.0, 0.0, 0.0),
                             max_tilt=math.radians(20.0), thrust_range=(0.1, 0.8),
                             anti_windup=False)],
        "se3": [rl.SE3Config(),
                rl.SE3Config(mode="attitude", k_x=9.0, k_omega=20.0,
                             thrust_range=(0.2, 0.95))],
        "open_loop": [rl.OpenLoop(),
                      rl.OpenLoop(rotor_speed=(330.0, 331.5, 330.0, 329.0),
                                  tilt=(math.radians(5.0), 0.0, math.radians(-7.5), 0.0))],
        "external": [rl.External(), rl.External(entry_point="my_package.control:Hover")],
    },
    "reference": {
        "setpoint": [rl.Setpoint(position=(0.4, -0.3, -0.2),
                                 attitude=(0.05, -0.04, math.radians(30.0))),
                     rl.Setpoint(position=(0.4, -0.3, -0.2), attitude=(0.0, 0.0, 0.1),
                                 shaping=rl.MinJerk(speed_max=1.0, acceleration_max=4.0))],
        "helix": [rl.Helix(radius=0.5, rate=2.0, climb_rate=0.4, t_start=0.05)],
        "circle": [rl.Circle(radius=0.5, period=1.0, position=(0.0, 0.0, -1.0))],
        "attitude_square": [rl.AttitudeSquare(amplitude=math.radians(10.0), period=0.1,
                                              axes=("roll", "pitch", "yaw"))],
    },
    "disturbance": {
        "wrench": [rl.ScheduledWrench(force=(1.5, -1.0, 0.5), torque=(0.02, -0.01, 0.03),
                                      t_start=0.05, t_end=0.2),
                   rl.ScheduledWrench(force=(0.0, 2.0, 0.0), frame="body")],
        "aero": [rl.Aero(body_linear=(0.3, 0.3, 0.5), body_quadratic=(0.1, 0.1, 0.2),
                         rotor_drag=2e-4, wind=(2.0, -1.0, 0.0), gust=(0.0, 3.0, 0.5),
                         gust_start=0.05, gust_duration=0.2)],
        # a fixed stream number: the same turbulence alone and as any row of a batch
        "dryden": [rl.Dryden(intensity=1.5, altitude=5.0, airspeed=4.0,
                             heading=math.radians(30.0), seed=7, vehicle=3)],
        "ground_effect": [rl.GroundEffect(rotor_radius=0.15, ground_z=0.0, height_max=2.0)],
    },
}
"""Small valid configs of each registered member (name -> one or more instances); the
member's default config, when it has one, is tried as well."""

REGISTRIES = {"controller": rl.CONTROLLERS, "reference": rl.REFERENCES,
              "disturbance": rl.DISTURBANCES}
MEMBERS = [(kind, name) for kind, reg in REGISTRIES.items() for name in reg.names()]
PRESET_OF_KIND = {"tilt_rotor": "paper2", "conventional": "paper1"}
DURATION = 0.3


def instances(kind: str, name: str) -> list[Any]:
    """The configs to try for a member: its default (if all its fields have one) and the
    instances above; fails the test when the member has none here."""
    given = INSTANCES[kind].get(name)
    if not given:
        pytest.fail(f"the {kind} {name!r} is registered but has no instance in "
                    f"tests/test_plugins.py INSTANCES: add a small valid config")
    out = list(given)
    try:
        out.insert(0, REGISTRIES[kind].get(name).config())
    except TypeError:          # a required field: no default config
        pass
    return out


def test_every_registered_plugin_has_instances_here():
    for kind, reg in REGISTRIES.items():
        missing = sorted(set(reg.names()) - set(INSTANCES[kind]))
        assert missing == [], f"{kind}s without instances in INSTANCES: {missing}"
        stale = sorted(set(INSTANCES[kind]) - set(reg.names()))
        assert stale == [], f"INSTANCES names {kind}s that are not registered: {stale}"
        for name in reg.names():
            assert all(type(c) is reg.get(name).config for c in INSTANCES[kind][name])


def test_the_vehicles_of_each_kind():
    for kind, preset in PRESET_OF_KIND.items():
        assert vehicle_kind(rl.load_preset(preset)) == kind
    assert set(PRESET_OF_KIND) == set(VEHICLE_KINDS)


# ----------------------------------------------------------------------------- configs


@pytest.mark.parametrize("kind, name", MEMBERS, ids=[f"{k}-{n}" for k, n in MEMBERS])
def test_config_round_trips_through_its_toml_table(kind, name):
    """``from_table(to_table(c)) == c`` for each instance; the same through the TOML text
    a run's ``scenario.toml`` holds (with the ``type`` key beside the fields, as there)."""
    cls = REGISTRIES[kind].get(name).config
    for c in instances(kind, name):
        table = cfg.to_table(c)
        assert cfg.from_table(cls, table, "(test)") == c
        text = to_toml({"type": name, **table})
        back = tomllib.loads(text)
        assert back.pop("type") == name
        assert cfg.from_table(cls, back, "(test)", skip=("type",)) == c, text


# ----------------------------------------------------------------------------- batches

VEHICLE = rl.load_preset("paper2")
STARTS = [(0.0, 0.0, 0.0), (0.3, -0.2, 0.1), (-0.1, 0.25, -0.3)]
"""Initial positions (m, NED) of the three vehicles of a batch."""


def _alone_and_batch(reference: Any, disturbances: tuple[Any, ...] = (),
                     batch_disturbances: np.ndarray | None = None
                     ) -> tuple[list[rl.SimResult], rl.BatchResult]:
    # a Scenario, because simulate_batch's own ``disturbances`` is the (B, NDP) array
    sc = rl.Scenario(vehicle=VEHICLE, controller=rl.LQRConfig(), reference=reference,
                     disturbances=disturbances, duration=DURATION)
    alone = [rl.simulate(sc, initial=rl.Initial(position=p)) for p in STARTS]
    X0 = np.stack([rl.Initial(position=p).state(VEHICLE) for p in STARTS])
    batch = rl.simulate_batch(sc, x0=X0, disturbances=batch_disturbances, record="full")
    return alone, batch


def _assert_same(alone: rl.SimResult, batch: rl.BatchResult, b: int) -> None:
    assert alone.ok and batch.ok[b]
    n = len(alone.t)
    assert batch.n_recorded[b] == n
    np.testing.assert_array_equal(batch.times[b, :n], alone.t)
    for k in ("x", "u", "r", "aux"):
        np.testing.assert_array_equal(getattr(batch, k)[b, :n], getattr(alone, k),
                                      err_msg=f"vehicle {b}: {k}")
    np.testing.assert_array_equal(batch.final_state[b], alone.x[-1])


REF_NAMES = rl.REFERENCES.names()


@pytest.mark.parametrize("name", REF_NAMES)
def test_reference_flies_bit_identical_alone_and_in_a_batch(name):
    for ref in INSTANCES["reference"][name]:
        alone, batch = _alone_and_batch(ref)
        for b, res in enumerate(alone):
            _assert_same(res, batch, b)
        assert np.any(alone[0].x != alone[1].x)                 # three different flights
        if (rl.REFERENCES.get(name).tracks or name == "attitude_square"
                or getattr(ref, "shaping", None) is not None):
            # the reference moves during the run (a shaped setpoint from each vehicle's
            # own start), and the recording shows it
            assert np.any(alone[0].r[-1] != alone[0].r[0])


DIST_NAMES = rl.DISTURBANCES.names()


@pytest.mark.parametrize("name", DIST_NAMES)
def test_disturbance_flies_bit_identical_alone_and_in_a_batch_and_only_on_its_vehicles(name):
    """Vehicles 0 and 2 of the batch have the disturbance, vehicle 1 has none: each equals
    its own single run, so a disturbance never touches a lane that does not have it (its
    ``active`` slot is 0 there; ``layout.EXT_NONE`` keeps that lane bit-identical)."""
    dist = instances("disturbance", name)[-1]
    need = rl.DISTURBANCES.get(name).acts_through      # flown beside it, e.g. dryden's aero
    dists = (dist,) + ((instances("disturbance", need)[-1],) if need else ())
    ref = rl.Setpoint(position=(0.2, 0.0, -0.5))
    with_d, _ = _alone_and_batch(ref, dists)
    without, _ = _alone_and_batch(ref, dists[1:])
    D = np.stack([rl.pack_disturbances(dists), rl.pack_disturbances(dists[1:]),
                  rl.pack_disturbances(dists)])
    _, batch = _alone_and_batch(ref, dists, batch_disturbances=D)
    for b, res in enumerate((with_d[0], without[1], with_d[2])):
        _assert_same(res, batch, b)
    assert np.abs(with_d[1].x - without[1].x).max() > 1e-6   # it does act


# ----------------------------------------------------------------------------- vehicles

REFUSALS = [(s.name, kind) for s in rl.CONTROLLERS for kind in VEHICLE_KINDS
            if kind not in s.vehicles]
ACCEPTS = [(s.name, kind) for s in rl.CONTROLLERS for kind in s.vehicles]


def test_lqr_and_lqi_fly_both_vehicles():
    # se3 flies only the conventional quadrotor: the refusal tests below cover it (and
    # tests/test_extending.py the same refusal with a plug-in that flies only the
    # tilt-rotor, pd_hover)
    for name in ("lqr", "lqi"):
        assert {(name, k) for k in VEHICLE_KINDS} <= set(ACCEPTS)
    assert rl.load_preset("paper1").tilt_max == 0.0


@pytest.mark.parametrize("name, kind", REFUSALS, ids=[f"{n}-{k}" for n, k in REFUSALS])
def test_controller_refuses_a_vehicle_it_does_not_fly_from_python(name, kind):
    config = instances("controller", name)[0]
    with pytest.raises(rl.ConfigError) as e:
        rl.simulate(rl.load_preset(PRESET_OF_KIND[kind]), config, rl.Setpoint(), duration=0.1)
    msg = str(e.value)
    assert "\n" not in msg
    assert name in msg and kind.replace("_", "-") in msg


def _scenario_file(tmp_path: Path, name: str, kind: str) -> Path:
    config = instances("controller", name)[0]
    table = {"name": f"{name}-on-{kind}", "vehicle": PRESET_OF_KIND[kind], "duration": 0.1,
             "controller": {"type": name, **cfg.to_table(config)},
             "reference": {"type": "setpoint"}}
    path = tmp_path / f"{name}-{kind}.toml"
    path.write_text(to_toml(table) + "\n")
    return path


@pytest.mark.parametrize("name, kind", REFUSALS, ids=[f"{n}-{k}" for n, k in REFUSALS])
def test_controller_refuses_a_vehicle_it_does_not_fly_from_the_cli(name, kind, tmp_path,
                                                                   capsys):
    path = _scenario_file(tmp_path, name, kind)
    rc = cli.main(["run", str(path), "--no-plots", "--out", str(tmp_path / "out")])
    out, err = capsys.readouterr()
    assert rc == 2
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert str(path) in lines[0] and "controller.type" in lines[0]
    assert name in lines[0] and kind.replace("_", "-") in lines[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name, kind", ACCEPTS, ids=[f"{n}-{k}" for n, k in ACCEPTS])
def test_controller_accepts_the_vehicles_it_flies(name, kind):
    for config in instances("controller", name):
        sc = rl.Scenario(vehicle=rl.load_preset(PRESET_OF_KIND[kind]), controller=config,
                         reference=rl.Setpoint(), duration=0.1)
        assert sc.controller_vector().shape == (L.NC,)


# ----------------------------------------------------------------------------- diagnostics


@pytest.mark.parametrize("spec", list(rl.CONTROLLERS), ids=rl.CONTROLLERS.names())
def test_controller_names_each_of_its_diagnostics(spec):
    names = spec.aux_names
    assert len(names) == L.NAUX
    assert len(set(names)) == L.NAUX
    assert all(isinstance(n, str) and n.isidentifier() for n in names)
