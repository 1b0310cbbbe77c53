"""The one declaration of every packed vector the compiled kernels share.

The kernels (numba) work on flat ``float64`` arrays; this module names each slot once so
that Python code, kernels, files and plots agree. Every index below is a module-level
integer, which numba treats as a compile-time constant.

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

# --- state -----------------------------------------------------------------------------
NX = 25
PX, PY, PZ = 0, 1, 2
VX, VY, VZ = 3, 4, 5
QW, QX, QY, QZ = 6, 7, 8, 9
WX, WY, WZ = 10, 11, 12
ROTOR0 = 13
TILT0 = 17
TILT_RATE0 = 21
RIGID_END = ROTOR0
"""Slots ``0:RIGID_END`` are the rigid body's (position, velocity, attitude, rates)."""

STATE_NAMES: tuple[str, ...] = (
    "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "p", "q", "r",
    "n1", "n2", "n3", "n4", "alpha1", "alpha2", "alpha3", "alpha4",
    "alpha_dot1", "alpha_dot2", "alpha_dot3", "alpha_dot4",
)

# --- command ---------------------------------------------------------------------------
NU = 8
CMD_ROTOR0 = 0
CMD_TILT0 = 4
COMMAND_NAMES: tuple[str, ...] = (
    "n1_cmd", "n2_cmd", "n3_cmd", "n4_cmd",
    "alpha1_cmd", "alpha2_cmd", "alpha3_cmd", "alpha4_cmd",
)

# --- vehicle and model parameters (packed by params.VehicleParams.pack) ------------------
PARAM_NAMES: tuple[str, ...] = (
    "mass", "g", "ixx", "iyy", "izz", "k_f", "k_m", "arm_length", "j_rotor", "j_tilt",
    "arm_angle1", "arm_angle2", "arm_angle3", "arm_angle4",
    "spin1", "spin2", "spin3", "spin4",
    "rotor_speed_max", "tilt_max", "tilt_rate_max",
    "motor_b", "motor_beta0", "motor_beta1", "motor_beta2", "motor_voltage_max",
    "motor_speed_gain", "rotor_tau", "servo_tau", "servo_wn", "servo_zeta",
    # model options (0/1 or an enumeration, stored as floats)
    "opt_small_angle", "opt_rigid_coupling", "opt_gyroscopic", "opt_servo_reaction",
    "opt_rotor_model", "opt_servo_model",
    # derived by params.derive from the arm angles (the hot loop's trig, computed once)
    "arm_cos1", "arm_cos2", "arm_cos3", "arm_cos4", "arm_sin1", "arm_sin2", "arm_sin3",
    "arm_sin4",
)
NP = len(PARAM_NAMES)
(P_MASS, P_G, P_IXX, P_IYY, P_IZZ, P_KF, P_KM, P_ARM, P_JR, P_JA,
 P_ARM_ANGLE0, _a2, _a3, _a4, P_SPIN0, _s2, _s3, _s4,
 P_NMAX, P_TILT_MAX, P_TILT_RATE_MAX,
 P_MB, P_MBETA0, P_MBETA1, P_MBETA2, P_VMAX, P_MKW, P_ROTOR_TAU, P_SERVO_TAU,
 P_SERVO_WN, P_SERVO_ZETA,
 P_SMALL_ANGLE, P_RIGID_COUPLING, P_GYRO, P_SERVO_REACTION,
 P_ROTOR_MODEL, P_SERVO_MODEL, P_ARM_COS0, _c2, _c3, _c4, P_ARM_SIN0, _n2, _n3, _n4) = range(NP)
DERIVED0 = P_ARM_COS0
"""Slots ``DERIVED0:NP`` are computed from the others by ``params.derive``."""

# enumerations of the actuator models
ROTOR_IDEAL, ROTOR_FIRST_ORDER, ROTOR_DC_MOTOR = 0, 1, 2
SERVO_IDEAL, SERVO_FIRST_ORDER, SERVO_SECOND_ORDER = 0, 1, 2
ROTOR_MODELS = {"ideal": ROTOR_IDEAL, "first_order": ROTOR_FIRST_ORDER,
                "dc_motor": ROTOR_DC_MOTOR}
SERVO_MODELS = {"ideal": SERVO_IDEAL, "first_order": SERVO_FIRST_ORDER,
                "second_order": SERVO_SECOND_ORDER}

# --- reference vector r (length NR), world NED / Euler ZYX ------------------------------
NR = 18
R_POS0, R_VEL0, R_ACC0 = 0, 3, 6
R_ATT0, R_ATT_RATE0, R_ATT_ACC0 = 9, 12, 15
REFERENCE_NAMES: tuple[str, ...] = (
    "x_ref", "y_ref", "z_ref", "vx_ref", "vy_ref", "vz_ref", "ax_ref", "ay_ref", "az_ref",
    "phi_ref", "theta_ref", "psi_ref", "phi_dot_ref", "theta_dot_ref", "psi_dot_ref",
    "phi_ddot_ref", "theta_ddot_ref", "psi_ddot_ref",
)

# --- controller diagnostics written beside each command ---------------------------------
NAUX = 8

# --- groups of vehicles in the compiled kernels -----------------------------------------
LANES = 64
"""Vehicles in one group. The per-step kernels keep every vector of a group's vehicles as
rows of one flat ``float64`` array ``G`` of ``rows * LANES`` entries: element ``k`` of the
vector whose rows start at row ``v`` is ``G[(v + k) * LANES + l]`` for the vehicle in lane
``l``. A loop over the lanes then reads consecutive memory in every row, which LLVM turns
into SIMD instructions (several vehicles per instruction); a lone vehicle is a group of one
lane, through the same code. The row bases are compile-time constants at every call site;
``rotorlab.group`` holds the indexing."""
