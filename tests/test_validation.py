"""Every public config object checks itself on construction (``__post_init__``) and a bad
value raises the same one-line ``ConfigError`` the TOML path gives, with the class name as
its source: ``VehicleParams: mass: must be positive, got -1``. Numpy scalars are numbers
like any other and pack bit for bit as the Python floats they equal. The geometry functions
refuse a parameter vector of the wrong shape instead of reading past its end, and
``perturbed_params`` refuses a spread that could draw a non-positive mass.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from rotorlab import geometry
from rotorlab import layout as L
from rotorlab import params
from rotorlab.control.lqr import LQRConfig
from rotorlab.control.smc import SMCConfig, SMCGains
from rotorlab.errors import ConfigError
from rotorlab.geometry import RotorGeometry
from rotorlab.params import (ModelOptions, MotorParams, VehicleParams, load_preset, pack,
                             preset_names, vehicle_from_dict, vehicle_to_dict)
from rotorlab.disturbances import ScheduledWrench
from rotorlab.references import Setpoint
from rotorlab.scenarios.objects import Scenario
from rotorlab.scenarios.scenario import load_scenario
from rotorlab.sim.batch import perturbed_params

P1 = load_preset("paper1")
P2 = load_preset("paper2")
GEO = P2.geometry
MOTOR = P1.motor
assert MOTOR is not None


def _assert_one_line(e: ConfigError, source: str, key: str) -> None:
    assert (e.source, e.key) == (source, key), str(e)
    text = str(e)
    assert "\n" not in text and text.startswith(f"{source}: {key}: "), text
    assert e.problem and text == f"{source}: {key}: {e.problem}"


def _motor(**kw: Any) -> MotorParams:
    return dataclasses.replace(MOTOR, **kw)


def _geometry(**kw: Any) -> RotorGeometry:
    return dataclasses.replace(GEO, **kw)


# (what to build, source, key, a word the problem must contain)
BAD: list[tuple[str, Callable[[], Any], str, str, str]] = [
    # ModelOptions
    ("variant-typo", lambda: ModelOptions(variant="simplifed"), "ModelOptions", "variant",
     "full, simplified"),
    ("rotor-model-unknown", lambda: ModelOptions(rotor_model="dc"), "ModelOptions",
     "rotor_model", "ideal, first_order, dc_motor"),
    ("servo-model-unknown", lambda: ModelOptions(servo_model="2nd"), "ModelOptions",
     "servo_model", "second_order"),
    ("variant-not-str", lambda: ModelOptions(variant=1), "ModelOptions", "variant",
     "one of"),
    ("flag-as-int", lambda: ModelOptions(gyroscopic=1), "ModelOptions", "gyroscopic",
     "True or False"),
    ("flag-as-str", lambda: ModelOptions(servo_reaction="no"), "ModelOptions",
     "servo_reaction", "True or False"),
    ("speed-gain-negative", lambda: ModelOptions(motor_speed_gain=-0.1), "ModelOptions",
     "motor_speed_gain", "negative"),
    ("speed-gain-nan", lambda: ModelOptions(motor_speed_gain=float("nan")), "ModelOptions",
     "motor_speed_gain", "finite"),
    # pack: vehicle and model meet
    ("dc-motor-without-motor", lambda: pack(P2, ModelOptions(rotor_model="dc_motor")),
     "ModelOptions", "rotor_model", "motor"),
    # SMCGains / SMCConfig
    ("smc-k-negative", lambda: SMCGains(k=-5, q=1.0, alpha=3.0), "SMCGains", "k", "positive"),
    ("smc-q-negative", lambda: SMCGains(5.0, -1.0, 3.0), "SMCGains", "q", "negative"),
    ("smc-alpha-zero", lambda: SMCGains(5.0, 1.0, 0.0), "SMCGains", "alpha", "positive"),
    ("smc-k-str", lambda: SMCGains("5", 1.0, 3.0), "SMCGains", "k", "number"),
    ("smc-k-bool", lambda: SMCGains(True, 1.0, 3.0), "SMCGains", "k", "number"),
    ("smc-k-inf", lambda: SMCGains(math.inf, 1.0, 3.0), "SMCGains", "k", "finite"),
    ("smc-mode-typo", lambda: SMCConfig(mode="positon"), "SMCConfig", "mode",
     "attitude, position"),
    ("smc-gains-not-gains", lambda: SMCConfig(attitude=(5.0, 1.0, 3.0)), "SMCConfig",
     "attitude", "SMCGains"),
    ("smc-boundary-negative", lambda: SMCConfig(boundary_layer=-0.01), "SMCConfig",
     "boundary_layer", "negative"),
    ("smc-max-tilt-zero", lambda: SMCConfig(max_tilt=0.0), "SMCConfig", "max_tilt",
     "positive"),
    # LQRConfig
    ("lqr-q-short", lambda: LQRConfig(q_position=(1.0,) * 5), "LQRConfig", "q_position",
     "6 entries"),
    ("lqr-r-long", lambda: LQRConfig(r_attitude=(1.0,) * 4), "LQRConfig", "r_attitude",
     "3 entries"),
    ("lqr-q-negative", lambda: LQRConfig(q_attitude=(15.0, 2.8, -1.0, 2.8, 15.0, 2.8)),
     "LQRConfig", "q_attitude[2]", "negative"),
    ("lqr-r-zero", lambda: LQRConfig(r_position=(0.0, 1.0, 1.0)), "LQRConfig",
     "r_position[0]", "positive"),
    ("lqr-r-nan", lambda: LQRConfig(r_attitude=(1.0, float("nan"), 1.0)), "LQRConfig",
     "r_attitude[1]", "finite"),
    ("lqr-q-scalar", lambda: LQRConfig(q_position=81.7), "LQRConfig", "q_position",
     "sequence"),
    ("lqr-q-str", lambda: LQRConfig(q_position="abcdef"), "LQRConfig", "q_position",
     "sequence"),
    ("lqr-q-2d", lambda: LQRConfig(q_position=np.eye(6)), "LQRConfig", "q_position",
     "shape"),
    ("lqr-feedforward-int", lambda: LQRConfig(feedforward=1), "LQRConfig", "feedforward",
     "True or False"),
    # a set iterates in hash order: {3.0, -4.0, 2.0} is not the position (3, -4, 2)
    ("lqr-q-set", lambda: LQRConfig(q_position={1.0, 2.0, 3.0, 4.0, 5.0, 6.0}), "LQRConfig",
     "q_position", "no order"),
    ("setpoint-position-set", lambda: Setpoint(position={3.0, -4.0, 2.0}), "Setpoint",
     "position", "no order"),
    # one disturbance where a sequence of them belongs was a bare TypeError
    ("scenario-one-disturbance", lambda: Scenario(
        vehicle=P2, controller=LQRConfig(), reference=Setpoint(),
        disturbances=ScheduledWrench(force=(0.0, 1.0, 0.0))), "Scenario", "disturbances",
     "list or tuple"),
    ("scenario-disturbances-none", lambda: Scenario(
        vehicle=P2, controller=LQRConfig(), reference=Setpoint(), disturbances=None),
     "Scenario", "disturbances", "list or tuple"),
    # VehicleParams
    ("mass-negative", lambda: P2.with_values(mass=-1), "VehicleParams", "mass",
     "must be positive, got -1"),
    ("mass-zero", lambda: P2.with_values(mass=0.0), "VehicleParams", "mass", "positive"),
    ("mass-nan", lambda: P2.with_values(mass=float("nan")), "VehicleParams", "mass",
     "finite"),
    ("mass-str", lambda: P2.with_values(mass="1.38"), "VehicleParams", "mass", "number"),
    ("mass-bool", lambda: P2.with_values(mass=True), "VehicleParams", "mass", "number"),
    ("mass-none", lambda: P2.with_values(mass=None), "VehicleParams", "mass", "number"),
    ("g-zero", lambda: P2.with_values(g=0.0), "VehicleParams", "g", "positive"),
    ("ixx-negative", lambda: P2.with_values(ixx=-0.0298), "VehicleParams", "ixx",
     "positive"),
    ("iyy-zero", lambda: P2.with_values(iyy=0), "VehicleParams", "iyy", "positive"),
    ("izz-inf", lambda: P2.with_values(izz=math.inf), "VehicleParams", "izz", "finite"),
    ("kf-negative", lambda: P2.with_values(k_f=-3.1e-5), "VehicleParams", "k_f",
     "negative"),
    ("km-negative", lambda: P2.with_values(k_m=-5.61e-7), "VehicleParams", "k_m",
     "negative"),
    ("j-rotor-negative", lambda: P2.with_values(j_rotor=-1e-5), "VehicleParams", "j_rotor",
     "negative"),
    ("j-tilt-negative", lambda: P2.with_values(j_tilt=-1e-5), "VehicleParams", "j_tilt",
     "negative"),
    ("tilt-max-negative", lambda: P2.with_values(tilt_max=-0.1), "VehicleParams",
     "tilt_max", "negative"),
    ("tilt-max-right-angle", lambda: P2.with_values(tilt_max=math.pi / 2), "VehicleParams",
     "tilt_max", "below pi/2"),
    ("rotor-speed-max-zero", lambda: P2.with_values(rotor_speed_max=0.0), "VehicleParams",
     "rotor_speed_max", "positive"),
    ("tilt-rate-max-negative", lambda: P2.with_values(tilt_rate_max=-1.0), "VehicleParams",
     "tilt_rate_max", "positive"),
    ("rotor-tau-zero", lambda: P2.with_values(rotor_tau=0.0), "VehicleParams", "rotor_tau",
     "positive"),
    ("servo-tau-zero", lambda: P2.with_values(servo_tau=0.0), "VehicleParams", "servo_tau",
     "positive"),
    ("servo-wn-zero", lambda: P2.with_values(servo_wn=0.0), "VehicleParams", "servo_wn",
     "positive"),
    ("servo-zeta-zero", lambda: P2.with_values(servo_zeta=0.0), "VehicleParams",
     "servo_zeta", "positive"),
    ("arm-negative", lambda: P2.with_values(arm_length=-0.25), "VehicleParams",
     "arm_length", "positive"),
    ("arm-str", lambda: P2.with_values(arm_length="0.25"), "VehicleParams", "arm_length",
     "number"),
    ("layout-unknown", lambda: P2.with_values(layout="hexa_x"), "VehicleParams", "layout",
     "tilt_plus, paper1_plus"),
    ("geometry-not-geometry", lambda: P2.with_values(geometry=(0.25, (0,) * 4, (1,) * 4)),
     "VehicleParams", "geometry", "RotorGeometry"),
    ("motor-not-motor", lambda: P2.with_values(motor=(1.0, 0.0, 0.0, 0.0, 12.0)),
     "VehicleParams", "motor", "MotorParams"),
    ("name-not-str", lambda: P2.with_values(name=2), "VehicleParams", "name", "string"),
    ("source-none", lambda: P2.with_values(source=None), "VehicleParams", "source",
     "string"),
    # RotorGeometry
    ("geometry-arm-negative", lambda: _geometry(arm_length=-0.25), "RotorGeometry",
     "arm_length", "positive"),
    ("geometry-arm-zero", lambda: _geometry(arm_length=0), "RotorGeometry", "arm_length",
     "positive"),
    ("geometry-three-angles", lambda: _geometry(arm_angles=(0.0, 1.0, 2.0)), "RotorGeometry",
     "arm_angles", "4 entries"),
    ("geometry-angle-nan", lambda: _geometry(arm_angles=(0.0, math.nan, 2.0, 3.0)),
     "RotorGeometry", "arm_angles[1]", "finite"),
    ("geometry-spin-half", lambda: _geometry(spins=(1.0, -1.0, 1.0, 0.5)), "RotorGeometry",
     "spins[3]", "+1 or -1"),
    ("geometry-spins-short", lambda: _geometry(spins=(1.0, -1.0)), "RotorGeometry", "spins",
     "4 entries"),
    ("layout-geometry-unknown", lambda: geometry.layout_geometry("hexa", 0.25),
     "layout_geometry", "name", "tilt_plus"),
    # MotorParams
    ("motor-b-zero", lambda: _motor(b=0.0), "MotorParams", "b", "positive"),
    ("motor-beta1-negative", lambda: _motor(beta1=-1.0), "MotorParams", "beta1", "negative"),
    ("motor-voltage-nan", lambda: _motor(voltage_max=math.nan), "MotorParams", "voltage_max",
     "finite"),
    ("motor-beta0-str", lambda: _motor(beta0="0"), "MotorParams", "beta0", "number"),
]


@pytest.mark.parametrize("build, source, key, word", [b[1:] for b in BAD],
                         ids=[b[0] for b in BAD])
def test_a_bad_value_raises_one_line_config_error_naming_class_and_key(build, source, key,
                                                                        word):
    with pytest.raises(ConfigError) as info:
        build()
    _assert_one_line(info.value, source, key)
    assert word in info.value.problem, str(info.value)


def test_the_message_reads_as_the_issue_asks():
    with pytest.raises(ConfigError) as info:
        P2.with_values(mass=-1)
    assert str(info.value) == "VehicleParams: mass: must be positive, got -1"
    with pytest.raises(ConfigError) as info:
        P2.with_values(mass=np.float64(-1.5))
    assert str(info.value) == "VehicleParams: mass: must be positive, got -1.5"


def test_a_thrust_free_plant_is_allowed_from_python():
    """``k_f = k_m = 0`` (the angular-momentum tests' plant) is a valid vehicle in Python,
    though a preset file must give positive coefficients."""
    v = dataclasses.replace(P2, k_f=0.0, k_m=0.0)
    P = pack(v, ModelOptions())
    assert P[L.P_KF] == 0.0 and P[L.P_KM] == 0.0
    d = vehicle_to_dict(P2)
    d["vehicle"]["k_f"] = 0.0
    with pytest.raises(ConfigError) as info:
        vehicle_from_dict(d, "my_preset.toml")
    _assert_one_line(info.value, "my_preset.toml", "vehicle.k_f")


def test_a_vehicle_built_field_by_field_is_checked_too():
    fields = {f.name: getattr(P2, f.name) for f in dataclasses.fields(P2)}
    fields["mass"] = -1
    with pytest.raises(ConfigError) as info:
        VehicleParams(**fields)
    _assert_one_line(info.value, "VehicleParams", "mass")


# ----------------------------------------------------------------------------- numpy scalars

_NUMERIC_VEHICLE = ("mass", "g", "ixx", "iyy", "izz", "k_f", "k_m", "j_rotor", "j_tilt",
                    "rotor_speed_max", "tilt_max", "tilt_rate_max", "rotor_tau", "servo_tau",
                    "servo_wn", "servo_zeta")


def _as(kind: Callable[[float], Any], v: VehicleParams) -> VehicleParams:
    """``v`` with every number (motor and geometry included) converted by ``kind``."""
    g = v.geometry
    geo = RotorGeometry(kind(g.arm_length), tuple(kind(a) for a in g.arm_angles),
                        tuple(kind(s) for s in g.spins))
    motor = None if v.motor is None else MotorParams(
        **{f.name: kind(getattr(v.motor, f.name)) for f in dataclasses.fields(v.motor)})
    return dataclasses.replace(v, geometry=geo, motor=motor,
                               **{k: kind(getattr(v, k)) for k in _NUMERIC_VEHICLE})


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("name", preset_names())
@pytest.mark.parametrize("kind", [np.float64, np.float32, np.longdouble],
                         ids=["float64", "float32", "longdouble"])
def test_numpy_scalars_are_numbers_and_pack_bit_identical(name, kind):
    v = load_preset(name)
    vn = _as(kind, v)
    vp = _as(lambda x: float(kind(x)), v)      # the Python floats the numpy values equal
    for f in _NUMERIC_VEHICLE:
        assert type(getattr(vn, f)) is float, f
    assert type(vn.arm_length) is float and all(type(a) is float for a in vn.geometry.spins)
    assert vn == vp
    for model in (ModelOptions(), ModelOptions(variant="simplified", servo_model="first_order")):
        assert _same_bits(pack(vn, model), pack(vp, model))
    if kind is np.float64:   # float64 holds the preset's own numbers exactly
        assert vn == v and _same_bits(pack(vn, ModelOptions()), pack(v, ModelOptions()))


def test_numpy_integers_and_booleans_are_accepted():
    vi = P2.with_values(mass=np.int64(2), rotor_speed_max=np.int32(1200),
                        arm_length=np.int64(1))
    vp = P2.with_values(mass=2, rotor_speed_max=1200, arm_length=1)
    assert type(vi.mass) is float and vi.mass == 2.0 and vi.arm_length == 1.0
    assert vi == vp
    m_np = ModelOptions(rigid_coupling=np.bool_(False), gyroscopic=np.bool_(True),
                        motor_speed_gain=np.float32(0.25))
    m_py = ModelOptions(rigid_coupling=False, gyroscopic=True, motor_speed_gain=0.25)
    assert type(m_np.rigid_coupling) is bool and m_np == m_py
    assert _same_bits(pack(vi, m_np), pack(vp, m_py))


def test_numpy_controller_settings_pack_bit_identical():
    P = pack(P1, ModelOptions())
    g_np = SMCGains(np.float64(4.5), np.int64(1), np.float32(2.5))
    g_py = SMCGains(4.5, 1.0, 2.5)
    assert g_np == g_py and type(g_np.q) is float
    s_np = SMCConfig(mode="position", attitude=g_np, boundary_layer=np.float64(0.05),
                     max_tilt=np.float64(math.radians(25.0)))
    s_py = SMCConfig(mode="position", attitude=g_py, boundary_layer=0.05,
                     max_tilt=math.radians(25.0))
    assert s_np == s_py and _same_bits(s_np.pack(P), s_py.pack(P))

    P = pack(P2, ModelOptions())
    q = np.array([81.7, 12.4, 81.7, 12.4, 81.7, 12.4])
    l_np = LQRConfig(q_position=q, r_position=[np.int64(1)] * 3, q_attitude=list(q / 5.0),
                     feedforward=np.bool_(True))
    l_py = LQRConfig(q_position=tuple(q.tolist()), r_position=(1.0, 1.0, 1.0),
                     q_attitude=tuple((q / 5.0).tolist()), feedforward=True)
    assert isinstance(l_np.q_position, tuple) and all(type(e) is float for e in l_np.q_position)
    assert l_np == l_py and _same_bits(l_np.pack(P), l_py.pack(P))


# ----------------------------------------------------------------------------- presets


@pytest.mark.parametrize("name", preset_names())
def test_a_preset_round_trips_through_its_dict(name):
    v = load_preset(name)
    back = vehicle_from_dict(vehicle_to_dict(v), "round-trip")
    assert back == v
    assert _same_bits(pack(back, ModelOptions()), pack(v, ModelOptions()))


def test_defaults_are_valid():
    ModelOptions(), SMCConfig(), LQRConfig()
    for name in preset_names():
        v = load_preset(name)
        pack(v, ModelOptions(rotor_model="first_order", servo_model="second_order"))
        if v.motor is not None:
            pack(v, ModelOptions(rotor_model="dc_motor"))


def _lenient_check_number(src: str, key: str, value: Any, **_: Any) -> float:
    return float(value)


@pytest.mark.parametrize("table, key, value, named", [
    ("vehicle", "mass", -1.0, "vehicle.mass"),
    ("vehicle", "servo_tau", 0.0, "vehicle.servo_tau"),
    ("vehicle", "arm_length", -0.25, "vehicle.arm_length"),
    ("vehicle", "tilt_max_deg", -5.0, "vehicle.tilt_max_deg"),
    ("motor", "beta1", -1.0, "motor.beta1"),
    ("motor", "b", 0.0, "motor.b"),
], ids=["mass", "servo-tau", "arm-length", "tilt-max", "motor-beta1", "motor-b"])
def test_a_check_only_the_dataclass_makes_still_names_the_preset_file_and_key(
        monkeypatch, table, key, value, named):
    """The TOML checks run first; with them switched off the dataclass's own check still
    reports the preset's source and its TOML key, not the class and field."""
    monkeypatch.setattr(params, "check_number", _lenient_check_number)
    d = vehicle_to_dict(P1)
    d[table][key] = value
    with pytest.raises(ConfigError) as info:
        vehicle_from_dict(d, "my_preset.toml")
    _assert_one_line(info.value, "my_preset.toml", named)


# ----------------------------------------------------------------------------- geometry


@pytest.fixture(scope="module")
def packed() -> np.ndarray:
    return pack(P2, ModelOptions())


@pytest.mark.parametrize("call, who", [
    (lambda P: geometry.wrench_matrix(np.zeros(3)), "wrench_matrix"),
    (lambda P: geometry.conventional_mixer(np.zeros(2)), "conventional_mixer"),
    (lambda P: geometry.paper1_mixer(np.zeros(L.NP + 1)), "paper1_mixer"),
    (lambda P: geometry.tilt_effectiveness(np.zeros(L.NP - 1), np.zeros(4)),
     "tilt_effectiveness"),
    (lambda P: geometry.wrench_matrix(np.tile(P, (2, 1))), "wrench_matrix"),
    (lambda P: geometry.wrench_matrix(P[:, None]), "wrench_matrix"),
    (lambda P: geometry.wrench_matrix(1.0), "wrench_matrix"),
    (lambda P: geometry.wrench_matrix("abc"), "wrench_matrix"),
    (lambda P: geometry.tilt_effectiveness(P, np.zeros(3)), "tilt_effectiveness"),
    (lambda P: geometry.tilt_effectiveness(P, 0.1), "tilt_effectiveness"),
    (lambda P: geometry.tilt_effectiveness(P, np.zeros((4, 1))), "tilt_effectiveness"),
], ids=["wrench-3", "mixer-2", "paper1-long", "tilt-short", "batch", "column", "scalar",
        "string", "alpha-3", "alpha-scalar", "alpha-column"])
def test_geometry_refuses_a_wrong_shape_with_one_line(packed, call, who):
    with pytest.raises(ValueError) as info:
        call(packed)
    text = str(info.value)
    assert "\n" not in text and text.startswith(who + ": "), text
    assert "shape" in text or "packed parameter vector" in text or "tilt angles" in text


def test_geometry_accepts_a_packed_list_as_its_array(packed):
    assert _same_bits(geometry.wrench_matrix(list(packed)), geometry.wrench_matrix(packed))
    assert _same_bits(geometry.paper1_mixer(list(packed)), geometry.paper1_mixer(packed))
    a = [0.1, -0.2, 0.3, 0.0]
    assert _same_bits(geometry.tilt_effectiveness(packed, a),
                      geometry.tilt_effectiveness(packed, np.array(a)))


# ----------------------------------------------------------------------------- batches


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("smc-attitude")


@pytest.mark.parametrize("kw, key", [
    ({"mass": 2.0}, "mass"),
    ({"mass": 1.0}, "mass"),
    ({"inertia": 1.5}, "inertia"),
    ({"arm_length": np.float64(1.0)}, "arm_length"),
    ({"k_f": -0.1}, "k_f"),
    ({"k_m": math.nan}, "k_m"),
    ({"mass": "0.1"}, "mass"),
], ids=["mass-2", "mass-1", "inertia", "arm-numpy", "kf-negative", "km-nan", "mass-str"])
def test_perturbed_params_refuses_a_spread_that_can_reach_zero(scenario, kw, key):
    with pytest.raises(ConfigError) as info:
        perturbed_params(scenario, 10, np.random.default_rng(0), **kw)
    _assert_one_line(info.value, "perturbed_params", key)


@pytest.mark.parametrize("n", [-1, 2.5, True])
def test_perturbed_params_refuses_a_bad_count(scenario, n):
    with pytest.raises(ConfigError) as info:
        perturbed_params(scenario, n, np.random.default_rng(0), mass=0.1)
    _assert_one_line(info.value, "perturbed_params", "n")


def test_perturbed_params_below_one_stays_positive(scenario):
    P = perturbed_params(scenario, np.int64(2000), np.random.default_rng(1), mass=0.99,
                         inertia=0.99, arm_length=0.99, k_f=0.99, k_m=0.99)
    assert P.shape == (2000, L.NP)
    for i in (L.P_MASS, L.P_IXX, L.P_IYY, L.P_IZZ, L.P_ARM, L.P_KF, L.P_KM):
        assert np.all(P[:, i] > 0.0)
