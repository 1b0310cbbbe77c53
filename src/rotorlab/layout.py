"""The one declaration of every packed vector the compiled kernels share.

The kernels (numba) work on flat ``float64`` arrays. Every such vector is a :class:`Layout`:
an ordered list of named, non-overlapping regions, each declared once here (or, for a
plug-in's own slots, in the plug-in's module with the same mechanism). The module-level
integers below are the regions' offsets, which numba treats as compile-time constants;
Python code, kernels, files and plots all take their names and offsets from here, and
``tests/test_layout.py`` checks that no two regions of a layout overlap and that each
fits its vector.

State vector ``x`` (length ``NX``), world frame NED, body frame FRD, SI units:

====================  =====  ==========================================================
slice                 unit   meaning
====================  =====  ==========================================================
``POS`` (0:3)         m      position of the centre of mass in the world frame
``VEL`` (3:6)         m/s    velocity in the world frame
``QUAT`` (6:10)       -      unit quaternion ``[w, x, y, z]``, body to world
``OMEGA`` (10:13)     rad/s  body rates ``[p, q, r]`` (FRD); with the small-angle
                             kinematics of the papers' eq. 9 these slots hold the Euler
                             rates instead (see ``models.dynamics``)
``ROTOR`` (13:17)     rad/s  rotor speeds ``n_i`` (non-negative)
``TILT`` (17:21)      rad    tilt angles ``alpha_i`` about each arm
``TILT_RATE`` (21:25) rad/s  tilt rates ``d alpha_i / dt``
====================  =====  ==========================================================

Command vector ``u`` (length ``NU``): rotor speed commands ``n_c`` (rad/s) then tilt
commands ``alpha_c`` (rad).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Region:
    """One named run of slots ``[start, start + size)`` of a packed vector."""

    name: str
    start: int
    size: int
    unit: str = ""
    doc: str = ""
    names: tuple[str, ...] = ()

    @property
    def stop(self) -> int:
        """One past the region's last slot."""
        return self.start + self.size

    @property
    def slice(self) -> slice:
        """The region as a slice of its vector."""
        return slice(self.start, self.stop)


class Layout:
    """An ordered set of named regions of one packed ``float64`` vector.

    ``add`` appends a region and returns its offset; ``capacity`` (when given) is the
    vector's fixed length, which the regions must fit. A plug-in declares its own slots as
    a ``Layout`` that starts where the shared part of its vector ends (``start``)."""

    def __init__(self, name: str, *, start: int = 0, capacity: int | None = None) -> None:
        self.name = name
        self.start = start
        self.capacity = capacity
        self.regions: dict[str, Region] = {}
        self._end = start

    def add(self, name: str, size: int = 1, *, unit: str = "", doc: str = "",
            names: tuple[str, ...] = ()) -> int:
        """Append region ``name`` of ``size`` slots; returns its first slot."""
        if name in self.regions:
            raise ValueError(f"layout {self.name}: region {name!r} declared twice")
        if size < 0:
            raise ValueError(f"layout {self.name}: region {name!r} has negative size")
        if names and len(names) != size:
            raise ValueError(f"layout {self.name}: region {name!r} has {size} slots but "
                             f"{len(names)} names")
        r = Region(name, self._end, size, unit, doc, names)
        if self.capacity is not None and r.stop > self.capacity:
            raise ValueError(f"layout {self.name}: region {name!r} ends at {r.stop}, past "
                             f"the vector's {self.capacity} slots")
        self.regions[name] = r
        self._end = r.stop
        return r.start

    @property
    def size(self) -> int:
        """Slots used, from 0 to the end of the last region."""
        return self._end

    def __getitem__(self, name: str) -> Region:
        return self.regions[name]

    def __iter__(self):  # type: ignore[no-untyped-def]
        return iter(self.regions.values())

    def slot_names(self) -> list[str]:
        """A name for every slot from ``start`` to ``size`` (region names where a region
        gives none: ``name[k]``)."""
        out = []
        for r in self:
            out += list(r.names) if r.names else (
                [r.name] if r.size == 1 else [f"{r.name}[{k}]" for k in range(r.size)])
        return out


NROTORS = 4
"""Rotors (and tilt servos) of every vehicle: the kernels unroll their loops over them."""

_R = NROTORS

# --- state -----------------------------------------------------------------------------
STATE = Layout("state")
PX = STATE.add("position", 3, unit="m", names=("x", "y", "z"),
               doc="centre of mass, world NED")
PY, PZ = PX + 1, PX + 2
VX = STATE.add("velocity", 3, unit="m/s", names=("vx", "vy", "vz"), doc="world NED")
VY, VZ = VX + 1, VX + 2
QW = STATE.add("quaternion", 4, names=("qw", "qx", "qy", "qz"),
               doc="unit quaternion [w, x, y, z], body to world")
QX, QY, QZ = QW + 1, QW + 2, QW + 3
WX = STATE.add("body_rates", 3, unit="rad/s", names=("p", "q", "r"),
               doc="body FRD (Euler rates with the eq. 9 kinematics)")
WY, WZ = WX + 1, WX + 2
ROTOR0 = STATE.add("rotor_speed", _R, unit="rad/s",
                   names=tuple(f"n{i + 1}" for i in range(_R)))
TILT0 = STATE.add("tilt", _R, unit="rad", names=tuple(f"alpha{i + 1}" for i in range(_R)))
TILT_RATE0 = STATE.add("tilt_rate", _R, unit="rad/s",
                       names=tuple(f"alpha_dot{i + 1}" for i in range(_R)))
NX = STATE.size
RIGID_END = ROTOR0
"""Slots ``0:RIGID_END`` are the rigid body's (position, velocity, attitude, rates)."""
STATE_NAMES: tuple[str, ...] = tuple(STATE.slot_names())

# --- command ---------------------------------------------------------------------------
COMMAND = Layout("command")
CMD_ROTOR0 = COMMAND.add("rotor_speed_cmd", _R, unit="rad/s",
                         names=tuple(f"n{i + 1}_cmd" for i in range(_R)))
CMD_TILT0 = COMMAND.add("tilt_cmd", _R, unit="rad",
                        names=tuple(f"alpha{i + 1}_cmd" for i in range(_R)))
NU = COMMAND.size
COMMAND_NAMES: tuple[str, ...] = tuple(COMMAND.slot_names())

# --- body wrench (what a wrench-level controller asks of the allocation) ----------------
WRENCH_NAMES: tuple[str, ...] = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
"""Body force (N) and moment (N m), FRD."""

# --- vehicle and model parameters (packed by params.pack) ------------------------------
PARAMS = Layout("params")
P_MASS = PARAMS.add("mass", unit="kg")
P_G = PARAMS.add("g", unit="m/s^2")
P_IXX = PARAMS.add("ixx", unit="kg m^2")
P_IYY = PARAMS.add("iyy", unit="kg m^2")
P_IZZ = PARAMS.add("izz", unit="kg m^2")
P_KF = PARAMS.add("k_f", unit="N/(rad/s)^2")
P_KM = PARAMS.add("k_m", unit="N m/(rad/s)^2")
P_ARM = PARAMS.add("arm_length", unit="m")
P_JR = PARAMS.add("j_rotor", unit="kg m^2")
P_JA = PARAMS.add("j_tilt", unit="kg m^2")
P_ARM_ANGLE0 = PARAMS.add("arm_angle", _R, unit="rad",
                          names=tuple(f"arm_angle{i + 1}" for i in range(_R)))
P_SPIN0 = PARAMS.add("spin", _R, names=tuple(f"spin{i + 1}" for i in range(_R)))
P_NMAX = PARAMS.add("rotor_speed_max", unit="rad/s")
P_TILT_MAX = PARAMS.add("tilt_max", unit="rad")
P_TILT_RATE_MAX = PARAMS.add("tilt_rate_max", unit="rad/s")
P_MB = PARAMS.add("motor_b", unit="rad/s^2/V")
P_MBETA0 = PARAMS.add("motor_beta0", unit="rad/s^2")
P_MBETA1 = PARAMS.add("motor_beta1", unit="1/s")
P_MBETA2 = PARAMS.add("motor_beta2", unit="1/rad")
P_VMAX = PARAMS.add("motor_voltage_max", unit="V")
P_MKW = PARAMS.add("motor_speed_gain", unit="V/(rad/s)")
P_ROTOR_TAU = PARAMS.add("rotor_tau", unit="s")
P_SERVO_TAU = PARAMS.add("servo_tau", unit="s")
P_SERVO_WN = PARAMS.add("servo_wn", unit="rad/s")
P_SERVO_ZETA = PARAMS.add("servo_zeta")
# model options (0/1 or an enumeration, stored as floats)
P_SMALL_ANGLE = PARAMS.add("opt_small_angle")
P_RIGID_COUPLING = PARAMS.add("opt_rigid_coupling")
P_GYRO = PARAMS.add("opt_gyroscopic")
P_SERVO_REACTION = PARAMS.add("opt_servo_reaction")
P_ROTOR_MODEL = PARAMS.add("opt_rotor_model")
P_SERVO_MODEL = PARAMS.add("opt_servo_model")
P_ROTOR_GROUP = PARAMS.add("opt_rotor_group_inertia")
# derived by params.derive from the arm angles (the hot loop's trig, computed once)
P_ARM_COS0 = PARAMS.add("arm_cos", _R, names=tuple(f"arm_cos{i + 1}" for i in range(_R)))
P_ARM_SIN0 = PARAMS.add("arm_sin", _R, names=tuple(f"arm_sin{i + 1}" for i in range(_R)))
NP = PARAMS.size
DERIVED0 = P_ARM_COS0
"""Slots ``DERIVED0:NP`` are computed from the others by ``params.derive``."""
PARAM_NAMES: tuple[str, ...] = tuple(PARAMS.slot_names())

# enumerations of the actuator models
ROTOR_IDEAL, ROTOR_FIRST_ORDER, ROTOR_DC_MOTOR = 0, 1, 2
SERVO_IDEAL, SERVO_FIRST_ORDER, SERVO_SECOND_ORDER = 0, 1, 2
ROTOR_MODELS = {"ideal": ROTOR_IDEAL, "first_order": ROTOR_FIRST_ORDER,
                "dc_motor": ROTOR_DC_MOTOR}
SERVO_MODELS = {"ideal": SERVO_IDEAL, "first_order": SERVO_FIRST_ORDER,
                "second_order": SERVO_SECOND_ORDER}

# --- reference r (length NR), world NED / Euler ZYX, what a reference plug-in writes -----
REFERENCE = Layout("reference")
R_POS0 = REFERENCE.add("position_ref", 3, unit="m", names=("x_ref", "y_ref", "z_ref"))
R_VEL0 = REFERENCE.add("velocity_ref", 3, unit="m/s", names=("vx_ref", "vy_ref", "vz_ref"))
R_ACC0 = REFERENCE.add("acceleration_ref", 3, unit="m/s^2",
                       names=("ax_ref", "ay_ref", "az_ref"))
R_ATT0 = REFERENCE.add("euler_ref", 3, unit="rad",
                       names=("phi_ref", "theta_ref", "psi_ref"))
R_ATT_RATE0 = REFERENCE.add("euler_rate_ref", 3, unit="rad/s",
                            names=("phi_dot_ref", "theta_dot_ref", "psi_dot_ref"))
R_ATT_ACC0 = REFERENCE.add("euler_acc_ref", 3, unit="rad/s^2",
                           names=("phi_ddot_ref", "theta_ddot_ref", "psi_ddot_ref"))
NR = REFERENCE.size
REFERENCE_NAMES: tuple[str, ...] = tuple(REFERENCE.slot_names())

# --- reference parameters Rp (length NRP): a shared base pose, then the kind's own slots --
NRP = 16
REF_PARAMS = Layout("reference_params", capacity=NRP)
RP_POS0 = REF_PARAMS.add("position", 3, unit="m", doc="base position, world NED")
RP_ATT0 = REF_PARAMS.add("attitude", 3, unit="rad", doc="base attitude, Euler ZYX")
RP_T_START = REF_PARAMS.add("t_start", unit="s", doc="when the motion starts")
RP_OWN0 = REF_PARAMS.size
"""First slot of a reference kind's own parameters (its ``Layout`` starts here)."""

# --- controller vector C (length NC): the controller's model of the vehicle, then the
# controller's own slots (each controller plug-in declares them from CM_OWN0) -------------
NC = 360
CONTROLLER = Layout("controller_common", capacity=NC)
CM_MASS = CONTROLLER.add("mass", unit="kg")
CM_G = CONTROLLER.add("g", unit="m/s^2")
CM_IXX = CONTROLLER.add("ixx", unit="kg m^2")
CM_IYY = CONTROLLER.add("iyy", unit="kg m^2")
CM_IZZ = CONTROLLER.add("izz", unit="kg m^2")
CM_NMAX = CONTROLLER.add("rotor_speed_max", unit="rad/s")
CM_TILT_MAX = CONTROLLER.add("tilt_max", unit="rad")
CM_PERIOD = CONTROLLER.add("control_period", unit="s",
                           doc="time between controller updates (0 outside a scenario)")
NALLOC_HEAD = 12
CM_ALLOC = CONTROLLER.add("allocation", NALLOC_HEAD + 208,
                          doc="the allocation's method, limits and matrices "
                          "(control.constrained.allocation_block): CA_* from here")
CA_METHOD, CA_NV, CA_RMIN, CA_SIDES, CA_MAXIT, CA_RATE = range(6)
"""Offsets in the allocation slots: method code (0 pinv_clip, 1 constrained), number of
variables (8 tilt-rotor, 4 conventional), ``n_min^2`` (rad^2/s^2), polygon sides, iteration
cap, tilt rate limit (rad/s, 0: none); then the six weights (``CA_WEIGHTS``) and, from
``NALLOC_HEAD``, ``A`` (6x8), ``A^+`` (8x6), ``A^T W`` (8x6) and ``H`` (8x8), row-major."""
CA_WEIGHTS = 6
CM_OWN0 = CONTROLLER.size
"""First slot of a controller's own parameters."""

NCS = 16
"""Controller state per vehicle (integrators, filters), zero at the start of a run."""
NCIN = NU + 1
"""Inputs a controller outside the kernel writes per vehicle: ``NU`` values (commands, or a
body wrench in the first six), then what they are (``control.external.IN_MODE``)."""

# --- controller diagnostics written beside each command ---------------------------------
NAUX = 8
ALLOC_NAMES = ("alloc_status", "alloc_iterations", "alloc_force_error", "alloc_moment_error")
"""The allocation's diagnostics of each update, recorded after the controller's ``NAUX``:
status code (``control.constrained.STATUS_NAMES``), active-set iterations, and the force
and moment errors of the command against the wrench asked for (N, N m)."""
NALLOC = len(ALLOC_NAMES)
NREC_AUX = NAUX + NALLOC
"""Diagnostics recorded per sample: the controller's, then the allocation's."""

# --- disturbances: parameters (NDP) and state (NDS) per vehicle; each disturbance
# kind owns a run of slots in both, assigned in registration order ------------------------
NDP_PLUGINS = 80
"""Slots of the disturbance vector that the registered disturbance plug-ins share."""
NDS = 16
EXTERNAL = Layout("external_wrench")
EXT_FORCE_WORLD0 = EXTERNAL.add("force_world", 3, unit="N", doc="world NED")
EXT_FORCE_BODY0 = EXTERNAL.add("force_body", 3, unit="N", doc="body FRD")
EXT_MOMENT_BODY0 = EXTERNAL.add("moment_body", 3, unit="N m", doc="body FRD")
NEXT = EXTERNAL.size
"""The disturbances' wrench on the body, evaluated at the start of each plant step and held
over it (as the command is): world-frame force, body-frame force and body-frame moment."""
EXT_NONE = -0.0
"""What an external wrench slot holds with no disturbance: adding -0.0 leaves every
number, signed zeros included, exactly as it is, so a run without disturbances is
bit-identical to the plant without the term."""

# --- sensors: what the controller sees instead of the true state (``rotorlab.sensors``);
# their parameters are the disturbance vector's last slots, after the plug-ins' ----------
SENSOR_PARAMS = Layout("sensor_params", start=NDP_PLUGINS)
SP_ACTIVE = SENSOR_PARAMS.add("active", doc="1 where the controller sees measurements")
SP_SEED = SENSOR_PARAMS.add("seed", doc="the noise stream's seed")
SP_VEHICLE = SENSOR_PARAMS.add("vehicle", doc="the stream's vehicle number (-1 until "
                               "prepared: the vehicle's index in its batch or study)")
SP_DELAY = SENSOR_PARAMS.add("delay_steps", doc="control periods of delay")
SP_STD0 = SENSOR_PARAMS.add("std", 4, names=("position_std", "velocity_std",
                                              "attitude_std", "body_rate_std"),
                            doc="noise standard deviations: m, m/s, rad, rad/s")
SP_BIAS0 = SENSOR_PARAMS.add("bias", 12, doc="biases: position (m), velocity (m/s), "
                             "attitude (rad, a body-frame rotation vector), body rates "
                             "(rad/s), 3 each")
NDP = SENSOR_PARAMS.size
"""Disturbance vector length: the plug-ins' ``NDP_PLUGINS`` slots, then the sensors'."""
NMEAS = RIGID_END
"""What a measurement holds: the rigid-body state (``STATE`` slots ``0:RIGID_END``); the
rotor speeds and tilts the controller reads stay true."""
MEAS_NAMES: tuple[str, ...] = tuple(n + "_meas" for n in STATE_NAMES[:RIGID_END])
SENSOR_DELAY_MAX = 16
"""Longest measurement delay, control periods."""

# --- what a controller outside the kernel observes beside the state ---------------------
OBSERVATION = Layout("observation")
OBS_EULER0 = OBSERVATION.add("euler", 3, unit="rad", doc="phi, theta, psi (ZYX)")
OBS_EULER_RATE0 = OBSERVATION.add("euler_rate", 3, unit="rad/s",
                                  doc="as the compiled controllers compute them")
NOBS = OBSERVATION.size

# --- what the run keeps of each vehicle ---------------------------------------------------
SUMMARY = Layout("summary")
S_POS_SQ = SUMMARY.add("position_error_sq_sum", unit="m^2")
S_POS_MAX = SUMMARY.add("position_error_max", unit="m")
S_ATT_SQ = SUMMARY.add("attitude_error_sq_sum", unit="rad^2")
S_ATT_MAX = SUMMARY.add("attitude_error_max", unit="rad")
S_ROTOR_MAX = SUMMARY.add("rotor_speed_max", unit="rad/s")
S_TILT_MAX = SUMMARY.add("tilt_max", unit="rad")
S_SAMPLES = SUMMARY.add("samples")
S_FLAGS = SUMMARY.add("allocation_flags", doc="bitwise OR of every update's flags")
S_SATURATED = SUMMARY.add("saturated_updates",
                          doc="controller updates whose allocation status was not "
                          "unconstrained")
NSUM = SUMMARY.size

LIMITS = Layout("limits")
LIM_FLIP_COS = LIMITS.add("flip_cos", doc="cosine of the flip limit")
LIM_OVERSPEED_FAILS = LIMITS.add("overspeed_fails", doc="1: a clipped rotor command fails")
LIM_SUMMARY_EVERY = LIMITS.add("summary_every", doc="plant steps between summary samples")
LIM_POS_ERR_SQ = LIMITS.add("position_error_max_sq", unit="m^2",
                            doc="square of limits.max_position_error_m (inf: no limit)")
LIM_SPEED_SQ = LIMITS.add("speed_max_sq", unit="m^2/s^2",
                          doc="square of limits.max_speed_m_s (inf: no limit)")
LIM_GROUND_Z = LIMITS.add("ground_z", unit="m",
                          doc="world NED z of the ground plane (inf: no ground)")
NLIM = LIMITS.size

# --- groups of vehicles in the compiled kernels -----------------------------------------
LANES = 64
"""Vehicles in one group. The per-step kernels keep every vector of a group's vehicles as
rows of one flat ``float64`` array ``G`` of ``rows * LANES`` entries: element ``k`` of the
vector whose rows start at row ``v`` is ``G[(v + k) * LANES + l]`` for the vehicle in lane
``l``. A loop over the lanes then reads consecutive memory in every row, which LLVM turns
into SIMD instructions (several vehicles per instruction); a lone vehicle is a group of one
lane, through the same code. The rows are declared in ``rotorlab.group``."""

ALL_LAYOUTS: tuple[Layout, ...] = (STATE, COMMAND, PARAMS, REFERENCE, REF_PARAMS,
                                   CONTROLLER, EXTERNAL, SENSOR_PARAMS, OBSERVATION,
                                   SUMMARY, LIMITS)
"""The shared layouts (plug-ins' own slots and the group rows are declared beside their
code); ``tests/test_layout.py`` checks every one."""
