"""Constrained, prioritised allocation: a weighted least-squares wrench within the actuator
limits, solved in the kernels by a primal active-set method (``allocation.method =
"constrained"``; the paper's ``"pinv_clip"`` stays the default).

**Variables.** The tilt-rotor's ``z = (N_l1, N_v1, ..., N_l4, N_v4)`` of paper 2 eq. 13
(rad^2/s^2), wrench ``A z`` (``geometry.wrench_matrix``); the conventional quadrotor's
``z = (n_1^2, ..., n_4^2)``, wrench ``A_0 z`` (the ``N_v`` columns). Commands follow exactly:
``n = |z_i|^(1/2)``, ``alpha = atan2(N_l, N_v)`` (a stopped rotor, ``z_i = 0``, keeps the tilt
of its window nearest the one it has).

**Limits.** Per tilting rotor, ``(N_l, N_v) = n^2 (sin alpha, cos alpha)`` must lie in the
annular sector ``n_min^2 <= r <= n_max^2``, ``theta_lo <= alpha <= theta_hi``, where the
tilt window is ``[-tilt_max, tilt_max]`` intersected with ``alpha_now +- tilt_rate_max T``
(``T`` the control period, ``alpha_now`` the tilt in the state). The sector is not convex
(the inner arc); its convex inner approximation is the polygon of

* the two edges of the wedge (``sin(alpha - theta_lo) >= 0``, ``sin(theta_hi - alpha) >=
  0``),
* ``K`` chords of the outer arc (``polygon_sides``), each ``z . u(phi_j) <= n_max^2
  cos(D / 2K)`` with ``D = theta_hi - theta_lo`` and ``phi_j`` the chord's middle, so the
  polygon is inscribed in the arc; the worst-case loss of one rotor's force is
  ``1 - cos(D / 2K)`` of ``k_f n_max^2``, at the middle of a chord (``sector_loss``);
* when ``n_min > 0``, the tangent to the inner arc at the wedge's middle, ``z . u(theta_c)
  >= n_min^2``: every point beyond it has ``r >= n_min^2``.

A conventional rotor's limit is the box ``n_min^2 <= z_i <= n_max^2`` (exact).

**Problem.** ``min 1/2 (A z - w)^T W (A z - w) + 1/2 eps |z|^2`` over the polygon, ``W =
diag(weights)`` on ``Fx, Fy, Fz, Mx, My, Mz`` (the conventional vehicle's thrust is ``-Fz``).
The default weights put the moments first (roll and pitch before yaw), then the forces;
``eps = 1e-6 tr(A^T W A) / n`` makes the minimiser unique (the tilt-rotor's ``A`` has a 2-D
null space), preferring low rotor effort among equally good wrenches.

**Fast path.** When the pseudo-inverse solution ``A^+ w`` lies in the true sectors (or the
box), it is the answer, exactly as ``pinv_clip`` gives it (status ``unconstrained``). Only
otherwise is the QP solved. ``_pinv_within_limits`` decides, on ``A^+ w`` itself; in the
kernels, the lanes whose control law's own command (the same ``A^+ w``) already shows it
within the limits skip even that (``_law_command_within_limits``, a cheap test over the
lanes).

**Solver.** Nocedal & Wright's primal active-set method (Numerical Optimization, 2nd ed.,
Algorithm 16.3), each equality-constrained step by the null-space method: every limit acts
on one rotor's variables, so the working set fixes a rotor (two limits: at their vertex),
leaves it a line (one) or leaves it free, and ``z = z_f + Z y`` with orthonormal columns of
``Z``; ``(Z^T H Z) y = -Z^T (H z_f - c)`` by Cholesky. This stays accurate where a
rate-limited tilt window makes a rotor's wedge thin and its two edges nearly parallel (the
range-space form ``A_W H^-1 A_W^T`` lost 3 digits there). It starts from a feasible point
(each rotor's sector centre moved toward ``A^+ w`` as far as its polygon allows), keeps
every iterate feasible (to ``1e-12 n_max^2``: a warm start's vertex, and the rounding of each
step), and stops after ``max_iterations``: a vehicle's answer depends on its
own numbers only, so it is bit-identical alone and in a batch, and a capped answer is still
within the limits.

**Warm start.** After a saturated update, the next one starts from its working set: the
polygons of consecutive updates are numbered alike (a tilt window's edge, chord ``j``, the
inner tangent), so each rotor whose last members still meet within its new polygon starts
there (their vertex, or the cold start projected onto the one line) with them in the
working set; the others start cold. The minimiser is unique (``eps`` above), so the answer
is the cold start's to the solver's tolerance; only the path to it is shorter. An update
within the limits (the fast path) makes the next saturated one start cold.

**Per update** (recorded beside the controller's diagnostics, ``ALLOC_NAMES``): the status
(``STATUS_*``), the iterations used and the force and moment errors ``|A z - w|`` (N,
N m). ``pinv_clip`` lanes report ``saturated`` when a command was clipped and the error of
the clipped command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import layout as L
from .. import validation as V
from .._jit import jit_alloc, jit_inline
from ..errors import ConfigError
from ..geometry import wrench_matrix
from ..group import (G_ALLOC, G_ASCR, G_ASOLVE, G_AWARM, G_C, G_CFLAGS, G_ROWS, G_U,
                     G_WREQ, G_X, GROUP, W, at)
from .allocation import (FLAG_NO_THRUST, FLAG_ROTOR_FLOOR, FLAG_ROTOR_LIMIT,
                         FLAG_TILT_LIMIT, allocate_tilt, mix_conventional)

METHODS = {"pinv_clip": 0, "constrained": 1}
"""``allocation.method`` and its code in ``layout.CM_ALLOC_METHOD``."""
STATUS_UNCONSTRAINED, STATUS_SATURATED, STATUS_INFEASIBLE, STATUS_CAPPED = 0, 1, 2, 3
STATUS_NAMES = {STATUS_UNCONSTRAINED: "unconstrained", STATUS_SATURATED: "saturated",
                STATUS_INFEASIBLE: "infeasible", STATUS_CAPPED: "iteration_cap"}
"""``unconstrained``: the pseudo-inverse solution is within the limits; ``saturated``: it is
not, and the QP attains the wrench (relative weighted error below ``ATTAINED``) through the
null space or the other rotors; ``infeasible``: the wrench is out of reach and the QP's
answer is the weighted best effort; ``iteration_cap``: ``max_iterations`` ran out, or a
step's reduced Hessian was not positive definite (the iterate, within the limits, is
used)."""
ALLOC_NAMES = L.ALLOC_NAMES
ATTAINED = 1e-4
"""Relative weighted wrench error below which a saturated update counts as attained."""
EPS_REL = 1e-6
MIN_WINDOW = 1e-4
"""Narrowest tilt window, rad (a tilt already at or past its limit): a wedge of zero width
would make its two edges one constraint twice."""
ACTIVE = 1e-9
"""A limit counts as active where its slack is below ``ACTIVE n_max^2`` (flags, warm
start)."""
MAX_SIDES = 8
MAX_ITERATIONS = 1000
NCON = L.NROTORS * (MAX_SIDES + 3)
SAT_FLAGS = FLAG_ROTOR_LIMIT | FLAG_TILT_LIMIT | FLAG_ROTOR_FLOOR

# constraint kinds (for the flags of an active limit)
_EDGE, _CHORD, _INNER, _FLOOR, _CEIL = 0, 1, 2, 3, 4
_KIND_FLAG = (FLAG_TILT_LIMIT, 0, FLAG_ROTOR_FLOOR, FLAG_ROTOR_FLOOR, 0)
"""The flag an active limit sets: a tilt window's edge ``tilt_limit``, a lower speed limit
``rotor_floor``; the upper speed limits none, since the constrained allocation never clips a
command (``rotor_limit`` means a clipped rotor, what ``limits.rotor_saturation = "fail"``
fails a run for)."""

# the flat scratch of one solve (rows G_ASCR of a group, one lane at a time)
_S_CON = 0                       # NCON x (v0, v1, c0, c1, b, kind)
_S_INW = _S_CON + 6 * NCON       # NCON flags: in the working set
_S_WL = _S_INW + NCON            # 8 working-set members
_S_Z = _S_WL + 8                 # iterate
_S_ZT = _S_Z + 8                 # the pseudo-inverse solution (the start's target)
_S_ZN = _S_ZT + 8                # the working set's minimiser
_S_C = _S_ZN + 8                 # c = A^T W w
_S_ZF = _S_C + 8                 # the working set's fixed part
_S_GR = _S_ZF + 8                # a gradient H z - c
_S_COL = _S_GR + 8               # 8 null-space columns (va, vb, da, db)
_S_M = _S_COL + 32               # Z^T H Z, then its Cholesky factor
_S_Y = _S_M + 64                 # the columns' coefficients
_S_LAM = _S_Y + 8                # multipliers, aligned with the working set
_S_WIN = _S_LAM + 8              # each rotor's tilt window (lo, hi)
_S_WP = _S_WIN + 8               # the last saturated update's working set
_S_FIX = _S_WP + 8               # per rotor: 1 where the working set fixes it
_S_END = _S_FIX + L.NROTORS
_AWARM_COUNT = G_AWARM + 2 * L.NROTORS
"""The ``allocation_warm`` row holding the working set's count (after its up to 8
members)."""
assert _S_END <= GROUP["allocation_scratch"].size * W, "allocation scratch too small"


@dataclass(frozen=True)
class Allocation:
    """How a controller's wrench becomes rotor speeds and tilts (``[allocation]``).

    Attributes:
        method: ``"pinv_clip"`` (paper 2 eq. 13-15: pseudo-inverse, each rotor clipped on
            its own) or ``"constrained"`` (the prioritised QP of this module).
        rotor_speed_min: lowest rotor speed the constrained allocation commands, rad/s.
        weights: weights of the squared errors of ``Fx, Fy, Fz`` (N^-2) and ``Mx, My, Mz``
            ((N m)^-2), body FRD; the conventional vehicle's thrust error is weighted by
            the ``Fz`` weight. Default: moments first (roll and pitch 1000, yaw 100), then
            forces (1).
        polygon_sides: chords ``K`` approximating each rotor's outer arc (1 to 8).
        max_iterations: the active-set method's fixed iteration cap.
        tilt_rate_limit: also limit each update's tilt change to ``tilt_rate_max`` times
            the control period.
    """

    method: str = field(default="pinv_clip", metadata={"doc": "pinv_clip or constrained"})
    rotor_speed_min: float = field(default=0.0, metadata={"unit": "rad/s"})
    weights: tuple[float, ...] = field(default=(1.0, 1.0, 1.0, 1000.0, 1000.0, 100.0),
                                       metadata={"doc": "Fx, Fy, Fz, Mx, My, Mz"})
    polygon_sides: int = 6
    max_iterations: int = 50
    tilt_rate_limit: bool = True

    def __post_init__(self) -> None:
        src = "Allocation"
        V.choice(src, "method", self.method, METHODS)
        object.__setattr__(self, "rotor_speed_min",
                           V.real(src, "rotor_speed_min", self.rotor_speed_min, nonneg=True))
        object.__setattr__(self, "weights",
                           V.vector(src, "weights", self.weights, 6, positive=True))
        V.integer(src, "polygon_sides", self.polygon_sides)
        V.integer(src, "max_iterations", self.max_iterations)
        if not 1 <= self.polygon_sides <= MAX_SIDES:
            raise ConfigError(src, "polygon_sides",
                              f"must be 1 to {MAX_SIDES}, got {self.polygon_sides}")
        if not 1 <= self.max_iterations <= MAX_ITERATIONS:
            raise ConfigError(src, "max_iterations",
                              f"must be 1 to {MAX_ITERATIONS}, got {self.max_iterations}")

    def check_hover(self, vehicle: object, source: str = "Allocation") -> None:
        """``ConfigError`` when the limits leave the vehicle no level hover: the hover speed
        ``sqrt(m g / (4 k_f))`` must lie within ``[rotor_speed_min, rotor_speed_max]`` (for
        the constrained allocation, within the polygon's reach)."""
        m, g, kf = vehicle.mass, vehicle.g, vehicle.k_f  # type: ignore[attr-defined]
        nmax = vehicle.rotor_speed_max  # type: ignore[attr-defined]
        n_hover = math.sqrt(m * g / (4.0 * kf)) if kf > 0 else math.inf
        if n_hover > nmax:
            raise ConfigError(source, "vehicle.rotor_speed_max",
                              f"{nmax:g} rad/s is below the hover speed {n_hover:.1f} rad/s: "
                              "no allocation can hold the vehicle")
        if self.method != "constrained":
            return
        if self.rotor_speed_min >= n_hover:
            raise ConfigError(source, "allocation.rotor_speed_min",
                              f"{self.rotor_speed_min:g} rad/s is not below the hover speed "
                              f"{n_hover:.1f} rad/s: no feasible hover")
        tilt = vehicle.tilt_max > 0.0  # type: ignore[attr-defined]
        inner = (nmax * nmax * math.cos(vehicle.tilt_max / self.polygon_sides)  # type: ignore[attr-defined]
                 if tilt else nmax * nmax)
        if self.rotor_speed_min ** 2 >= inner:
            raise ConfigError(source, "allocation.rotor_speed_min",
                              f"{self.rotor_speed_min:g} rad/s leaves a rotor's polygon empty "
                              f"(its chords reach down to {math.sqrt(inner):.1f} rad/s)")
        reach = nmax * math.sqrt(math.cos(sector_loss_angle(2.0 * vehicle.tilt_max,  # type: ignore[attr-defined]
                                                            self.polygon_sides))) if (
            tilt and self.polygon_sides % 2) else nmax
        if n_hover > reach:
            raise ConfigError(source, "allocation.polygon_sides",
                              f"with {self.polygon_sides} sides the polygon reaches only "
                              f"{reach:.1f} rad/s at zero tilt, below the hover speed "
                              f"{n_hover:.1f} rad/s: use an even number of sides")


def sector_loss_angle(span: float, sides: int) -> float:
    """Half the angle of one chord, rad: ``span / (2 sides)``."""
    return span / (2.0 * sides)


def sector_loss(span: float, sides: int) -> float:
    """Worst-case fraction of one rotor's largest force the polygon loses: ``1 -
    cos(span / 2 sides)`` (``span``: the tilt window, rad)."""
    return 1.0 - math.cos(sector_loss_angle(span, sides))


def allocation_block(config: Allocation, P: np.ndarray, tilt: bool) -> np.ndarray:
    """The ``layout.CM_ALLOC*`` slots of a controller vector: method, limits, and the
    matrices ``A``, ``A^+``, ``A^T W`` and ``H`` of the nominal vehicle ``P``."""
    P = np.asarray(P, dtype=float)
    out = np.zeros(L.CONTROLLER["allocation"].size)
    A8 = wrench_matrix(P)
    A = A8 if tilt else A8[:, 1::2]
    nv = A.shape[1]
    Wt = np.asarray(config.weights, dtype=float)
    AtWA = A.T @ (Wt[:, None] * A)
    H = AtWA + EPS_REL * np.trace(AtWA) / nv * np.eye(nv)
    pad = np.zeros((6, 8))
    pad[:, :nv] = A
    pinv = np.zeros((8, 6))
    pinv[:nv] = np.linalg.pinv(A)
    aw = np.zeros((8, 6))
    aw[:nv] = A.T * Wt[None, :]
    hess = np.zeros((8, 8))
    hess[:nv, :nv] = H
    rate = P[L.P_TILT_RATE_MAX] if config.tilt_rate_limit else 0.0
    head = [METHODS[config.method], nv, config.rotor_speed_min ** 2, config.polygon_sides,
            config.max_iterations, rate, *Wt]
    out[:L.NALLOC_HEAD] = head
    out[L.NALLOC_HEAD:] = np.concatenate([pad.ravel(), pinv.ravel(), aw.ravel(),
                                          hess.ravel()])
    return out


# ---------------------------------------------------------------------------- kernels

@jit_inline
def _sc(k: int) -> np.uint64:
    # index of element k of the flat scratch
    return np.uint64(G_ASCR * W + k)


@jit_inline
def _con(G: np.ndarray, n: int, v0: int, v1: int, c0: float, c1: float, b: float,
         kind: int) -> int:
    j = _S_CON + 6 * n
    G[_sc(j)], G[_sc(j + 1)], G[_sc(j + 2)] = v0, v1, c0
    G[_sc(j + 3)], G[_sc(j + 4)], G[_sc(j + 5)] = c1, b, kind
    return n + 1


@jit_inline
def _slack(G: np.ndarray, i: int, z: int) -> float:
    # a_i . z - b_i for constraint i at the scratch vector from z
    j = _S_CON + 6 * i
    v0, v1 = int(G[_sc(j)]), int(G[_sc(j + 1)])
    return G[_sc(j + 2)] * G[_sc(z + v0)] + G[_sc(j + 3)] * G[_sc(z + v1)] - G[_sc(j + 4)]


@jit_inline
def _dot_a(G: np.ndarray, i: int, v: int) -> float:
    # a_i . v for the scratch vector from v
    j = _S_CON + 6 * i
    v0, v1 = int(G[_sc(j)]), int(G[_sc(j + 1)])
    return G[_sc(j + 2)] * G[_sc(v + v0)] + G[_sc(j + 3)] * G[_sc(v + v1)]


@jit_inline
def _tilt_polygon(G: np.ndarray, n: int, i: int, lo: float, hi: float, R: float,
                  rmin: float, K: int) -> tuple[int, float, float, float]:
    """Rotor ``i``'s polygon (module docstring) appended from constraint ``n``, for its
    tilt window ``lo .. hi`` (rad), ``R``, ``rmin`` the limits of ``n^2`` (rad^2/s^2) and
    ``K`` chords. Returns the next constraint's number, ``sin`` and ``cos`` of the
    window's middle and ``cos`` of half a chord's angle. The directions ``lo + k d / 2``
    (``d`` a chord's angle: the chords' middles at odd ``k``, the window's middle at
    ``K``, its upper edge at ``2 K``) come from ``lo``'s by turning it through ``d / 2``
    ``k`` times: two sine-cosine pairs per rotor instead of ``K + 3`` (``K + 4`` with a
    lower speed limit). The turns' rounding (some ``K`` units of the last place) moves a
    limit by about ``1e-15 n_max^2``."""
    v0, v1 = 2 * i, 2 * i + 1
    sl, cl = math.sin(lo), math.cos(lo)
    d2 = 0.5 * (hi - lo) / K
    sh, ch = math.sin(d2), math.cos(d2)
    rc = R * ch
    n = _con(G, n, v0, v1, cl, -sl, 0.0, _EDGE)
    n = _con(G, n, v0, v1, 0.0, 0.0, 0.0, _EDGE)       # the upper edge, below
    sp, cp, st, ct = sl, cl, sl, cl
    for k in range(1, 2 * K + 1):
        sp, cp = sp * ch + cp * sh, cp * ch - sp * sh
        if k % 2 == 1:
            n = _con(G, n, v0, v1, -sp, -cp, -rc, _CHORD)
        if k == K:
            st, ct = sp, cp
    j = _S_CON + 6 * (n - K - 1)                         # the upper edge's row
    G[_sc(j + 2)], G[_sc(j + 3)] = -cp, sp
    if rmin > 0.0:
        n = _con(G, n, v0, v1, st, ct, rmin, _INNER)
    return n, st, ct, ch


@jit_inline
def _tilt_window(G: np.ndarray, l: int, i: int, amax: float,
                 step: float) -> tuple[float, float]:
    """Rotor ``i``'s tilt window ``(lo, hi)`` in lane ``l``, rad: ``[-amax, amax]`` and,
    with the tilt-rate limit (``step > 0``: the largest tilt change in one update, rad),
    within ``step`` of the tilt now (``G_X``); at least ``MIN_WINDOW`` wide."""
    lo, hi = -amax, amax
    if step > 0.0:
        a = G[at(G_X + L.TILT0 + i, l)]
        lo, hi = max(lo, a - step), min(hi, a + step)
        if lo > hi - MIN_WINDOW:          # the tilt is at or past its limit
            hi = min(max(a, -amax + MIN_WINDOW), amax)
            lo = hi - MIN_WINDOW
    return lo, hi


@jit_inline
def _pinv_within_limits(G: np.ndarray, l: int, pv: int, nv: int, R: float, rmin: float,
                        amax: float, step: float) -> bool:
    """Whether lane ``l``'s pseudo-inverse solution ``A^+ w`` lies within the true limits
    (each tilting rotor's annular sector, each conventional rotor's box): the fast path's
    decision, made on ``A^+ w`` itself (``constrained_lane``, and so ``allocate``). Writes
    ``A^+ w`` (rad^2/s^2) to scratch ``_S_ZT``, the solver's start target, and on the
    tilt-rotor every rotor's tilt window (``_tilt_window``) to ``_S_WIN``, which the
    polygons and the commands use. ``pv``: the first row of ``A^+`` (8 x 6, row-major) in
    the controller vector; ``nv``: 8 (tilt-rotor) or 4; ``R``, ``rmin``: the upper and lower
    limits of ``n^2``, rad^2/s^2; ``amax``, ``step``: the tilt limit and the largest tilt
    change in one update (0: none), rad."""
    for r in range(nv):
        s = 0.0
        for k in range(6):
            s += G[at(pv + 6 * r + k, l)] * G[at(G_WREQ + k, l)]
        G[_sc(_S_ZT + r)] = s
    within = True
    for i in range(L.NROTORS):
        if nv == 8:
            lo, hi = _tilt_window(G, l, i, amax, step)
            G[_sc(_S_WIN + 2 * i)], G[_sc(_S_WIN + 2 * i + 1)] = lo, hi
            if within:                        # past the first rotor outside, windows only
                nl, nvv = G[_sc(_S_ZT + 2 * i)], G[_sc(_S_ZT + 2 * i + 1)]
                r2 = math.sqrt(nl * nl + nvv * nvv)
                within = r2 <= R and r2 >= rmin and lo <= math.atan2(nl, nvv) <= hi
        elif within:
            s = G[_sc(_S_ZT + i)]
            within = rmin <= s <= R
    return within


@jit_inline
def _start_rotor(G: np.ndarray, first: int, last: int, v0: int, v1: int, c0: float,
                 c1: float) -> None:
    # the iterate's rotor part: from the interior point (c0, c1) toward the pseudo-inverse
    # solution (scratch _S_ZT), as far as the rotor's constraints first .. last - 1 allow
    d0 = G[_sc(_S_ZT + v0)] - c0
    d1 = G[_sc(_S_ZT + v1)] - c1 if v1 != v0 else 0.0
    t = 1.0
    for q in range(first, last):
        j = _S_CON + 6 * q
        ad = G[_sc(j + 2)] * d0 + G[_sc(j + 3)] * d1
        if ad < 0.0:
            room = G[_sc(j + 2)] * c0 + G[_sc(j + 3)] * c1 - G[_sc(j + 4)]
            t = min(t, max(room, 0.0) / -ad)
    G[_sc(_S_Z + v0)] = c0 + t * d0
    if v1 != v0:
        G[_sc(_S_Z + v1)] = c1 + t * d1


@jit_inline
def _block(G: np.ndarray, m: int, v0: int) -> tuple[int, int]:
    # the (at most two) working-set members acting on the block whose first variable is v0
    q1, q2 = -1, -1
    for q in range(m):
        if int(G[_sc(_S_CON + 6 * int(G[_sc(_S_WL + q)]))]) == v0:
            if q1 < 0:
                q1 = q
            else:
                q2 = q
    return q1, q2


@jit_inline
def _column(G: np.ndarray, k: int, va: int, vb: int, da: float, db: float) -> int:
    j = _S_COL + 4 * k
    G[_sc(j)], G[_sc(j + 1)], G[_sc(j + 2)], G[_sc(j + 3)] = va, vb, da, db
    return k + 1


@jit_inline
def _face(G: np.ndarray, i: int) -> tuple[float, float, float, float]:
    """Constraint ``i``'s line ``a . z = b`` on its rotor's variables (``z`` in
    rad^2/s^2): ``(a0, a1, b, |a|^2)``, ``a1 = 0`` on a conventional rotor. A rotor with
    one working-set member has its fixed part at the line's foot ``b a / |a|^2``
    (``_equality_step``) and its warm start at the cold start's projection onto the line
    (``_warm_rotor``); one with two, at their ``_vertex``."""
    j = _S_CON + 6 * i
    a0, a1 = G[_sc(j + 2)], G[_sc(j + 3)]
    return a0, a1, G[_sc(j + 4)], a0 * a0 + a1 * a1


@jit_inline
def _vertex(G: np.ndarray, i1: int, i2: int) -> tuple[float, float]:
    # intersection of constraints i1 and i2 (one rotor's two variables)
    a0, a1, b, _ = _face(G, i1)
    c0, c1, e, _ = _face(G, i2)
    det = a0 * c1 - a1 * c0
    return (b * c1 - a1 * e) / det, (a0 * e - b * c0) / det


@jit_inline
def _equality_step(G: np.ndarray, l: int, hv: int, nv: int, m: int) -> bool:
    """The minimiser on the working set (``m`` members in scratch ``_S_WL``) into
    ``_S_ZN``, by the null-space method: each rotor's working-set members fix it (two: at
    their vertex), leave it a line (one) or leave it free (none), so ``z = z_f + Z y`` with
    ``Z``'s columns orthonormal and one rotor each, and ``(Z^T H Z) y = -Z^T (H z_f - c)``
    (Cholesky). ``False`` if ``Z^T H Z`` is not positive definite."""
    tilt = nv == 8
    ncol = 0
    for i in range(L.NROTORS):
        v0 = 2 * i if tilt else i
        v1 = v0 + 1 if tilt else v0
        q1, q2 = _block(G, m, v0)
        G[_sc(_S_FIX + i)] = 1.0 if (q2 >= 0 if tilt else q1 >= 0) else 0.0
        if q1 < 0:
            G[_sc(_S_ZF + v0)] = 0.0
            ncol = _column(G, ncol, v0, v0, 1.0, 0.0)
            if tilt:
                G[_sc(_S_ZF + v1)] = 0.0
                ncol = _column(G, ncol, v1, v1, 1.0, 0.0)
        elif q2 < 0:
            c0, c1, b, nn = _face(G, int(G[_sc(_S_WL + q1)]))
            if tilt:
                G[_sc(_S_ZF + v0)] = b * c0 / nn
                G[_sc(_S_ZF + v1)] = b * c1 / nn
                r = math.sqrt(nn)
                ncol = _column(G, ncol, v0, v1, -c1 / r, c0 / r)
            else:
                G[_sc(_S_ZF + v0)] = b / c0
        else:
            x0, x1 = _vertex(G, int(G[_sc(_S_WL + q1)]), int(G[_sc(_S_WL + q2)]))
            G[_sc(_S_ZF + v0)], G[_sc(_S_ZF + v1)] = x0, x1
    # the gradient at z_f, H z_f - c (into _S_GR)
    for r in range(nv):
        s = -G[_sc(_S_C + r)]
        for k in range(nv):
            s += G[at(hv + 8 * r + k, l)] * G[_sc(_S_ZF + k)]
        G[_sc(_S_GR + r)] = s
    for p in range(ncol):
        jp = _S_COL + 4 * p
        pa, pb = int(G[_sc(jp)]), int(G[_sc(jp + 1)])
        da, db = G[_sc(jp + 2)], G[_sc(jp + 3)]
        for q in range(p + 1):
            jq = _S_COL + 4 * q
            qa, qb = int(G[_sc(jq)]), int(G[_sc(jq + 1)])
            ea, eb = G[_sc(jq + 2)], G[_sc(jq + 3)]
            G[_sc(_S_M + 8 * p + q)] = (
                da * (G[at(hv + 8 * pa + qa, l)] * ea + G[at(hv + 8 * pa + qb, l)] * eb)
                + db * (G[at(hv + 8 * pb + qa, l)] * ea + G[at(hv + 8 * pb + qb, l)] * eb))
        G[_sc(_S_Y + p)] = -(da * G[_sc(_S_GR + pa)] + db * G[_sc(_S_GR + pb)])
    # Cholesky M = L L^T (lower triangle, in place), then L L^T y = rhs
    for q in range(ncol):
        for p in range(q + 1):
            s = G[_sc(_S_M + 8 * q + p)]
            for k in range(p):
                s -= G[_sc(_S_M + 8 * q + k)] * G[_sc(_S_M + 8 * p + k)]
            if p == q:
                if not s > 0.0:
                    return False
                G[_sc(_S_M + 8 * q + q)] = math.sqrt(s)
            else:
                G[_sc(_S_M + 8 * q + p)] = s / G[_sc(_S_M + 8 * p + p)]
    for q in range(ncol):
        s = G[_sc(_S_Y + q)]
        for k in range(q):
            s -= G[_sc(_S_M + 8 * q + k)] * G[_sc(_S_Y + k)]
        G[_sc(_S_Y + q)] = s / G[_sc(_S_M + 8 * q + q)]
    for q in range(ncol - 1, -1, -1):
        s = G[_sc(_S_Y + q)]
        for k in range(q + 1, ncol):
            s -= G[_sc(_S_M + 8 * k + q)] * G[_sc(_S_Y + k)]
        G[_sc(_S_Y + q)] = s / G[_sc(_S_M + 8 * q + q)]
    for r in range(nv):
        G[_sc(_S_ZN + r)] = G[_sc(_S_ZF + r)]
    for q in range(ncol):
        jq = _S_COL + 4 * q
        qa, qb = int(G[_sc(jq)]), int(G[_sc(jq + 1)])
        G[_sc(_S_ZN + qa)] += G[_sc(_S_Y + q)] * G[_sc(jq + 2)]
        if qb != qa:
            G[_sc(_S_ZN + qb)] += G[_sc(_S_Y + q)] * G[_sc(jq + 3)]
    return True


@jit_inline
def _multipliers(G: np.ndarray, l: int, hv: int, nv: int, m: int) -> None:
    # the working set's multipliers at _S_ZN into _S_LAM (aligned with _S_WL): per rotor,
    # its gradient H z - c = sum lambda_i a_i over its members
    for r in range(nv):
        s = -G[_sc(_S_C + r)]
        for k in range(nv):
            s += G[at(hv + 8 * r + k, l)] * G[_sc(_S_ZN + k)]
        G[_sc(_S_GR + r)] = s
    tilt = nv == 8
    for i in range(L.NROTORS):
        v0 = 2 * i if tilt else i
        v1 = v0 + 1 if tilt else v0
        q1, q2 = _block(G, m, v0)
        g0 = G[_sc(_S_GR + v0)]
        g1 = G[_sc(_S_GR + v1)] if tilt else 0.0
        if q1 < 0:
            continue
        a0, a1, _b, nn = _face(G, int(G[_sc(_S_WL + q1)]))
        if q2 < 0:
            G[_sc(_S_LAM + q1)] = (g0 * a0 + g1 * a1) / nn
        else:
            c0, c1, _e, _nc = _face(G, int(G[_sc(_S_WL + q2)]))
            det = a0 * c1 - a1 * c0
            G[_sc(_S_LAM + q1)] = (g0 * c1 - g1 * c0) / det
            G[_sc(_S_LAM + q2)] = (a0 * g1 - a1 * g0) / det


@jit_inline
def _active_set(G: np.ndarray, l: int, hv: int, nv: int, ncon: int, maxit: int,
                scale: float, gscale: float, m0: int) -> tuple[int, bool, int]:
    """Nocedal & Wright Algorithm 16.3 from the feasible iterate ``_S_Z``; returns the
    iterations used and whether it converged. ``scale``: size of ``z`` (its step
    tolerance), ``gscale``: size of the gradient (the multipliers' tolerance). The
    working set starts with the ``m0`` members in ``_S_WL`` (flagged in ``_S_INW``), all
    active at the iterate. Returns ``(iterations, converged, members at the end)``."""
    m = m0
    tol_p = 1e-11 * scale
    tol_lam = 1e-11 * gscale
    it = 0
    # after a full step the iterate is the working set's minimiser _S_ZN, which depends on
    # the working set only: the next iteration's equality step would give it again, bit
    # for bit, and a zero step (to rounding), so that iteration goes straight to the
    # multipliers
    at_minimiser = False
    while it < maxit:
        it += 1
        if not at_minimiser:
            if not _equality_step(G, l, hv, nv, m):
                return it, False, m
            pmax = 0.0
            for r in range(nv):
                pmax = max(pmax, abs(G[_sc(_S_ZN + r)] - G[_sc(_S_Z + r)]))
            at_minimiser = pmax <= tol_p
        if at_minimiser:
            at_minimiser = False
            _multipliers(G, l, hv, nv, m)
            worst, qw = -tol_lam, -1
            for q in range(m):
                if G[_sc(_S_LAM + q)] < worst:
                    worst, qw = G[_sc(_S_LAM + q)], q
            for r in range(nv):
                G[_sc(_S_Z + r)] = G[_sc(_S_ZN + r)]
            if qw < 0:
                return it, True, m
            G[_sc(_S_INW + int(G[_sc(_S_WL + qw)]))] = 0.0
            for q in range(qw, m - 1):
                G[_sc(_S_WL + q)] = G[_sc(_S_WL + q + 1)]
            m -= 1
            continue
        # step toward the solution, stopped by the first constraint it would cross
        alpha, block = 1.0, -1
        for i in range(ncon):
            if G[_sc(_S_INW + i)] != 0.0:
                continue
            j = _S_CON + 6 * i
            v0, v1 = int(G[_sc(j)]), int(G[_sc(j + 1)])
            if G[_sc(_S_FIX + (v0 // 2 if v1 != v0 else v0))] != 0.0:
                continue            # the rotor is already fixed (its step is zero)
            ad = (G[_sc(j + 2)] * (G[_sc(_S_ZN + v0)] - G[_sc(_S_Z + v0)])
                  + G[_sc(j + 3)] * (G[_sc(_S_ZN + v1)] - G[_sc(_S_Z + v1)]))
            if ad < 0.0:
                t = max(_slack(G, i, _S_Z), 0.0) / -ad
                if t < alpha:
                    alpha, block = t, i
        for r in range(nv):
            z = G[_sc(_S_Z + r)]
            G[_sc(_S_Z + r)] = z + alpha * (G[_sc(_S_ZN + r)] - z)
        if block >= 0 and m < nv:
            G[_sc(_S_INW + block)] = 1.0
            G[_sc(_S_WL + m)] = block
            m += 1
        at_minimiser = block < 0
    return it, False, m


@jit_inline
def _warm_rotor(G: np.ndarray, first: int, last: int, v0: int, v1: int, mp: int, m: int,
                R: float) -> int:
    """Warm start of the rotor whose limits are constraints ``first .. last - 1``: the last
    saturated update's working-set members among them (``mp`` members in ``_S_WP``; the
    polygons of consecutive updates are numbered alike, one constraint for one limit)
    join the working set (``m`` members so far; the new count is returned) if the point
    where they hold is within the rotor's limits: their vertex (two members), or the
    projection of the cold start onto the line (one), which then replaces the rotor's part
    of the iterate. Otherwise the rotor keeps its cold start and no members."""
    q1, q2 = -1, -1
    for q in range(mp):
        i = int(G[_sc(_S_WP + q)])
        if first <= i < last:
            if q1 < 0:
                q1 = i
            else:
                q2 = i
    if q1 < 0:
        return m
    if q2 >= 0:
        x0, x1 = _vertex(G, q1, q2)
    else:
        c0, c1, b, nn = _face(G, q1)
        z1 = G[_sc(_S_Z + v1)] if v1 != v0 else 0.0
        e = (c0 * G[_sc(_S_Z + v0)] + c1 * z1 - b) / nn
        x0, x1 = G[_sc(_S_Z + v0)] - e * c0, z1 - e * c1
    if not (math.isfinite(x0) and math.isfinite(x1)):
        return m
    for i in range(first, last):
        if i != q1 and i != q2:
            j = _S_CON + 6 * i
            if G[_sc(j + 2)] * x0 + G[_sc(j + 3)] * x1 - G[_sc(j + 4)] < -1e-12 * R:
                return m
    G[_sc(_S_Z + v0)] = x0
    if v1 != v0:
        G[_sc(_S_Z + v1)] = x1
    G[_sc(_S_INW + q1)] = 1.0
    G[_sc(_S_WL + m)] = q1
    m += 1
    if q2 >= 0:
        G[_sc(_S_INW + q2)] = 1.0
        G[_sc(_S_WL + m)] = q2
        m += 1
    return m


@jit_inline
def constrained_lane(G: np.ndarray, l: int) -> None:
    """The constrained allocation of lane ``l``: reads the wrench asked for (``G_WREQ``,
    body FRD, N and N m), the allocation slots of its controller vector and its tilts
    (``G_X``); writes the command ``G_U``, the flags ``G_CFLAGS`` and ``G_ALLOC``."""
    c = G_C + L.CM_ALLOC
    hd = c + L.NALLOC_HEAD
    av, pv, wv, hv = hd, hd + 48, hd + 96, hd + 144
    nv = int(G[at(c + L.CA_NV, l)])
    rmin = G[at(c + L.CA_RMIN, l)]
    K = int(G[at(c + L.CA_SIDES, l)])
    maxit = int(G[at(c + L.CA_MAXIT, l)])
    step = G[at(c + L.CA_RATE, l)] * G[at(G_C + L.CM_PERIOD, l)]
    nmax = G[at(G_C + L.CM_NMAX, l)]
    amax = G[at(G_C + L.CM_TILT_MAX, l)]
    R = nmax * nmax
    tilt = nv == 8
    # the common case returns here, before the polygons are built
    a0 = G_ALLOC
    if _pinv_within_limits(G, l, pv, nv, R, rmin, amax, step):
        G[at(a0, l)], G[at(a0 + 1, l)] = STATUS_UNCONSTRAINED, 0.0
        G[at(a0 + 2, l)], G[at(a0 + 3, l)] = 0.0, 0.0
        G[at(_AWARM_COUNT, l)] = 0.0       # the next saturated update starts cold
        return
    # after a saturated update, start from its working set: consecutive updates mostly
    # share their active limits
    mp = int(G[at(_AWARM_COUNT, l)])
    for q in range(mp):
        G[_sc(_S_WP + q)] = G[at(G_AWARM + q, l)]
    # c = A^T W w, the polygons and the feasible start
    gscale = 0.0
    for r in range(nv):
        s2 = 0.0
        for k in range(6):
            s2 += G[at(wv + 6 * r + k, l)] * G[at(G_WREQ + k, l)]
        G[_sc(_S_C + r)] = s2
        gscale = max(gscale, abs(s2))
    ncon, m = 0, 0
    for i in range(L.NROTORS):
        first = ncon
        if tilt:
            lo, hi = G[_sc(_S_WIN + 2 * i)], G[_sc(_S_WIN + 2 * i + 1)]
            ncon, st, ct, ch = _tilt_polygon(G, ncon, i, lo, hi, R, rmin, K)
            rs = 0.5 * (max(rmin, 0.0) + R * ch)
            _start_rotor(G, first, ncon, 2 * i, 2 * i + 1, rs * st, rs * ct)
            v0, v1 = 2 * i, 2 * i + 1
        else:
            ncon = _con(G, ncon, i, i, 1.0, 0.0, rmin, _FLOOR)
            ncon = _con(G, ncon, i, i, -1.0, 0.0, -R, _CEIL)
            _start_rotor(G, first, ncon, i, i, 0.5 * (rmin + R), 0.0)
            v0, v1 = i, i
        for q in range(first, ncon):
            G[_sc(_S_INW + q)] = 0.0
        m = _warm_rotor(G, first, ncon, v0, v1, mp, m, R)
    it, ok, m = _active_set(G, l, hv, nv, ncon, maxit, R, gscale, m)
    for q in range(m):
        G[at(G_AWARM + q, l)] = G[_sc(_S_WL + q)]
    G[at(_AWARM_COUNT, l)] = m
    # commands, flags of the active limits, and the wrench error
    flags = int(G[at(G_CFLAGS, l)]) & FLAG_NO_THRUST
    for i in range(ncon):
        if abs(_slack(G, i, _S_Z)) <= ACTIVE * R:
            flags |= _KIND_FLAG[int(G[_sc(_S_CON + 6 * i + 5)])]
    for i in range(L.NROTORS):
        if tilt:
            nl, nvv = G[_sc(_S_Z + 2 * i)], G[_sc(_S_Z + 2 * i + 1)]
            n = min(math.sqrt(math.sqrt(nl * nl + nvv * nvv)), nmax)
            G[at(G_U + L.CMD_ROTOR0 + i, l)] = n
            # within the window (a stopped rotor, z_i = 0, keeps the tilt nearest its own)
            lo, hi = G[_sc(_S_WIN + 2 * i)], G[_sc(_S_WIN + 2 * i + 1)]
            ang = math.atan2(nl, nvv) if n > 0.0 else G[at(G_X + L.TILT0 + i, l)]
            G[at(G_U + L.CMD_TILT0 + i, l)] = min(max(ang, lo), hi)
        else:
            G[at(G_U + L.CMD_ROTOR0 + i, l)] = min(math.sqrt(max(G[_sc(_S_Z + i)], 0.0)),
                                                   nmax)
            G[at(G_U + L.CMD_TILT0 + i, l)] = 0.0
    G[at(G_CFLAGS, l)] = flags
    ef, em, werr, wref = wrench_error(G, l, av, _sc(_S_Z), 1, nv)
    if not ok:
        status = STATUS_CAPPED
    elif werr <= (ATTAINED ** 2) * wref:
        status = STATUS_SATURATED
    else:
        status = STATUS_INFEASIBLE
    G[at(a0, l)], G[at(a0 + 1, l)] = status, it
    G[at(a0 + 2, l)], G[at(a0 + 3, l)] = ef, em


@jit_inline
def wrench_error(G: np.ndarray, l: int, av: int, z0: np.uint64, stride: int,
                 nv: int) -> tuple[float, float, float, float]:
    """``(|F - F_req|, |M - M_req|, e^T W e, w^T W w)`` (N, N m, then weighted squares) of
    lane ``l``'s ``z`` (``nv`` values at flat index ``z0`` with ``stride``) against the
    wrench ``w`` asked for (``G_WREQ``), ``e = A z - w``; ``A`` from row ``av``, ``W`` the
    controller vector's weights."""
    ef, em, werr, wref = 0.0, 0.0, 0.0, 0.0
    for k in range(6):
        wk = G[at(G_C + L.CM_ALLOC + L.CA_WEIGHTS + k, l)]
        s = -G[at(G_WREQ + k, l)]
        for r in range(nv):
            s += G[at(av + 8 * k + r, l)] * G[z0 + np.uint64(stride * r)]
        if k < 3:
            ef += s * s
        else:
            em += s * s
        werr += wk * s * s
        wref += wk * G[at(G_WREQ + k, l)] ** 2
    return math.sqrt(ef), math.sqrt(em), werr, wref


@jit_inline
def _command_error(G: np.ndarray, l: int) -> None:
    # a pinv_clip lane whose command was clipped: the error of the command it got, its z
    # rebuilt in the scratch
    c = G_C + L.CM_ALLOC
    nv = int(G[at(c + L.CA_NV, l)])
    for i in range(L.NROTORS):
        n2 = G[at(G_U + L.CMD_ROTOR0 + i, l)] ** 2
        if nv == 8:
            a = G[at(G_U + L.CMD_TILT0 + i, l)]
            G[_sc(_S_Z + 2 * i)] = n2 * math.sin(a)
            G[_sc(_S_Z + 2 * i + 1)] = n2 * math.cos(a)
        else:
            G[_sc(_S_Z + i)] = n2
    ef, em, _werr, _wref = wrench_error(G, l, c + L.NALLOC_HEAD, _sc(_S_Z), 1, nv)
    G[at(G_ALLOC + 2, l)], G[at(G_ALLOC + 3, l)] = ef, em


@jit_inline
def _law_command_within_limits(G: np.ndarray, l: int) -> bool:
    """Whether lane ``l``'s control law's own command (``A^+ w`` through ``tilt_commands``
    or ``rotor_commands``, in ``G_U``) shows ``A^+ w`` within the limits: it clipped
    nothing, every speed is above the lower limit and, with the tilt-rate limit, every tilt
    within one update's step of the tilt now. ``_pinv_within_limits`` asks the same of
    ``A^+ w`` itself and is the decision; this cheaper form, on numbers the law has already
    computed, vectorises over the lanes, and ``allocation_pass`` uses it only to let a lane
    keep the law's command without going on to ``constrained_lane`` (which then decides
    the others). The two can differ only at the very boundary of a limit (rounding: the
    law's own products, ``n = |z_i|^(1/2)`` and ``atan2``; the floor is strict here) and
    where ``_tilt_window`` widens a window narrower than ``MIN_WINDOW`` (a step below
    ``MIN_WINDOW / 2``)."""
    c = G_C + L.CM_ALLOC
    rmin = G[at(c + L.CA_RMIN, l)]
    step = G[at(c + L.CA_RATE, l)] * G[at(G_C + L.CM_PERIOD, l)]
    if int(G[at(c + L.CA_NV, l)]) != 8:
        step = 0.0
    u, x = G_U + L.CMD_ROTOR0, G_X + L.TILT0
    t = G_U + L.CMD_TILT0
    n0, n1 = G[at(u, l)], G[at(u + 1, l)]
    n2, n3 = G[at(u + 2, l)], G[at(u + 3, l)]
    d0, d1 = abs(G[at(t, l)] - G[at(x, l)]), abs(G[at(t + 1, l)] - G[at(x + 1, l)])
    d2, d3 = abs(G[at(t + 2, l)] - G[at(x + 2, l)]), abs(G[at(t + 3, l)] - G[at(x + 3, l)])
    within_rate = step <= 0.0 or (d0 <= step and d1 <= step and d2 <= step and d3 <= step)
    return ((int(G[at(G_CFLAGS, l)]) & SAT_FLAGS) == 0 and within_rate
            and min(min(n0 * n0, n1 * n1), min(n2 * n2, n3 * n3)) > rmin)


@jit_inline
def allocation_pass(G: np.ndarray, nl: int) -> None:
    """After a control law's update of lanes ``0:nl``: the constrained allocation of the
    lanes whose controller vector asks for it (their command replaced), and every lane's
    ``G_ALLOC`` (a ``pinv_clip`` lane: ``saturated`` when its flags say it was clipped,
    with the clipped command's wrench error). The lane loops run only in a group where some
    lane needs them."""
    m = G_C + L.CM_ALLOC + L.CA_METHOD
    constrained, clipped = False, False
    for l in range(nl):
        sat = (int(G[at(G_CFLAGS, l)]) & SAT_FLAGS) != 0
        G[at(G_ALLOC, l)] = STATUS_SATURATED if sat else STATUS_UNCONSTRAINED
        G[at(G_ALLOC + 1, l)] = 0.0
        G[at(G_ALLOC + 2, l)] = 0.0
        G[at(G_ALLOC + 3, l)] = 0.0
        clipped = clipped or sat
        constrained = constrained or G[at(m, l)] != 0.0
    if clipped:
        for l in range(nl):
            if G[at(m, l)] == 0.0 and (int(G[at(G_CFLAGS, l)]) & SAT_FLAGS) != 0:
                _command_error(G, l)
    if constrained:
        # first, where the law's own pseudo-inverse command shows A^+ w within the limits:
        # no constrained_lane (the common case: this check vectorises over the lanes,
        # constrained_lane's _pinv_within_limits does not); it decides the others
        solve = False
        for l in range(nl):
            inside = G[at(m, l)] != 0.0 and _law_command_within_limits(G, l)
            G[at(_AWARM_COUNT, l)] = 0.0 if inside else G[at(_AWARM_COUNT, l)]
            G[at(G_ASOLVE, l)] = 0.0 if inside or G[at(m, l)] == 0.0 else 1.0
            solve = solve or G[at(G_ASOLVE, l)] != 0.0
        if solve:
            for l in range(nl):
                if G[at(G_ASOLVE, l)] != 0.0:
                    constrained_lane(G, l)


@jit_alloc
def _one_vehicle(w: np.ndarray, C: np.ndarray, tilt: np.ndarray, u: np.ndarray,
                 z: np.ndarray, diag: np.ndarray, warm: np.ndarray) -> None:
    # constrained_lane on a group of one vehicle in lane 0; u holds the pinv_clip command
    # on entry (kept when the pseudo-inverse solution is within the limits) and diag[NALLOC]
    # its flags, warm the G_AWARM rows on entry and on return
    G = np.zeros(G_ROWS * W)
    for k in range(warm.shape[0]):
        G[at(G_AWARM + k, 0)] = warm[k]
    for k in range(C.shape[0]):
        G[at(G_C + k, 0)] = C[k]
    for k in range(6):
        G[at(G_WREQ + k, 0)] = w[k]
    for i in range(L.NROTORS):
        G[at(G_X + L.TILT0 + i, 0)] = tilt[i]
    for k in range(L.NU):
        G[at(G_U + k, 0)] = u[k]
    G[at(G_CFLAGS, 0)] = diag[L.NALLOC]
    constrained_lane(G, 0)
    for k in range(L.NU):
        u[k] = G[at(G_U + k, 0)]
    for k in range(L.NALLOC):
        diag[k] = G[at(G_ALLOC + k, 0)]
    diag[L.NALLOC] = G[at(G_CFLAGS, 0)]
    for r in range(z.shape[0]):
        z[r] = G[_sc(_S_Z + r)]
    for k in range(warm.shape[0]):
        warm[k] = G[at(G_AWARM + k, 0)]


@dataclass(frozen=True)
class AllocationResult:
    """One allocation (``allocate``): the command ``u`` (``layout.COMMAND``: rotor speeds,
    rad/s, then tilts, rad), the variables ``z`` it came from (rad^2/s^2: the tilt-rotor's
    ``N_l1, N_v1, ...``, the conventional rotors' ``n^2``), the status (``STATUS_NAMES``),
    the active-set iterations, the force and moment errors ``|A z - w|`` (N, N m), the
    flags (``control.allocation.FLAG_*``) and the working set the solver ended with (the
    indices of the active limits; empty on the fast path), where the next update's
    solve starts (``allocate(..., warm_start=this)``)."""

    u: np.ndarray
    z: np.ndarray
    status: str
    iterations: int
    force_error: float
    moment_error: float
    flags: int
    working_set: tuple[int, ...] = ()


def allocate(wrench: np.ndarray, C: np.ndarray, tilt: np.ndarray | None = None,
             warm_start: AllocationResult | None = None) -> AllocationResult:
    """The allocation a controller vector ``C`` (``set_allocation``) makes of body wrench
    ``wrench`` (FRD, N and N m: ``Fx, Fy, Fz, Mx, My, Mz``; the conventional vehicle's
    thrust is ``-Fz``, its ``Fx, Fy`` ignored), with the tilts now at ``tilt`` (rad, for the
    tilt-rate limit; default zero): the kernels' own code, on one vehicle. ``warm_start``:
    the previous update's result, whose working set the solve starts from, as the kernels
    do from one update to the next (default: a cold start)."""
    w = np.array(wrench, dtype=float).reshape(6)
    C = np.ascontiguousarray(C, dtype=float).reshape(L.NC)
    t = np.zeros(L.NROTORS) if tilt is None else np.ascontiguousarray(tilt, dtype=float)
    if t.shape != (L.NROTORS,):
        raise ValueError(f"allocate: tilt must be {L.NROTORS} angles (rad), got shape "
                         f"{t.shape}")
    b = C[L.CM_ALLOC:]
    nv = int(b[L.CA_NV])
    o = L.NALLOC_HEAD
    A = b[o:o + 48].reshape(6, 8)[:, :nv]
    pinv = b[o + 48:o + 96].reshape(8, 6)[:nv]
    if nv == 4:
        w[:2] = 0.0                 # the conventional vehicle's wrench, as rotor_commands has it
    z0 = pinv @ w
    # the pinv_clip command, kept where A^+ w is within the limits (the kernels' fast path)
    u = np.zeros(L.NU)
    if nv == 8:
        flags = allocate_tilt(w, np.ascontiguousarray(pinv), C[L.CM_NMAX], C[L.CM_TILT_MAX],
                              u)
    else:
        mixer = np.vstack([-A[2], A[3:6]])     # [T, Mx, My, Mz] = mixer n^2, T = -Fz
        flags = mix_conventional(-w[2], w[3], w[4], w[5], np.linalg.inv(mixer),
                                 C[L.CM_NMAX], u)
    z = np.zeros(nv)
    diag = np.zeros(L.NALLOC + 1)
    if b[L.CA_METHOD] == 0.0:
        raise ValueError("allocate: the controller vector's allocation is pinv_clip; "
                         "design it with set_allocation(C, Allocation(method="
                         "'constrained'), P)")
    warm = np.zeros(GROUP["allocation_warm"].size)
    if warm_start is not None:
        ws = warm_start.working_set
        warm[:len(ws)], warm[-1] = ws, len(ws)
    diag[L.NALLOC] = flags
    _one_vehicle(w, C, t, u, z, diag, warm)
    if diag[0] == STATUS_UNCONSTRAINED:
        z = z0
    return AllocationResult(u=u, z=z, status=STATUS_NAMES[int(diag[0])],
                            iterations=int(diag[1]), force_error=float(diag[2]),
                            moment_error=float(diag[3]), flags=int(diag[L.NALLOC]),
                            working_set=tuple(int(q) for q in warm[:int(warm[-1])]))
