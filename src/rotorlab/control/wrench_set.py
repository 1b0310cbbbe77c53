"""The attainable wrench set: 2-D slices of the body wrenches (N, N m, FRD) the actuators
can produce, computed from the actuator limits and the exact wrench map
(``rl.wrench_set``, ``rotorlab design NAME --wrench-set``).

The actuators are the rotor speeds ``n_i`` in ``[0, rotor_speed_max]`` and, on a
tilt-rotor, the tilts ``alpha_i`` in ``[-tilt_max, tilt_max]``. In the variables
``N_l,i = n_i^2 sin(alpha_i)``, ``N_v,i = n_i^2 cos(alpha_i)`` the wrench is linear,
``w = A N`` (``geometry.wrench_matrix``), and each rotor's ``(N_l, N_v)`` ranges over a
circular sector of radius ``rotor_speed_max^2`` and half-angle ``tilt_max`` about the
``N_v`` axis. A slice holds four of the six wrench components at the hover wrench
(``control.design.hover_wrench``) and lets the other two vary:

* **Conventional quadrotor** (``tilt_max = 0``): the sector is the segment ``N_l = 0``,
  ``0 <= n^2 <= rotor_speed_max^2``, so the set is the image of a box under a linear map, a
  convex polytope, and the slice is one too. It is computed exactly: its vertices are the
  images of the vertices of ``{n^2 in box, held components = hover}`` (each one a choice of
  bounds for some rotors and a linear solve for the others), and the slice is their convex
  hull, which may be a polygon, a segment or a point (a conventional rotor cannot push
  sideways: the ``Fx``-``Fy`` slice of its force set is the hover point alone).
* **Tilt-rotor**: a sector with ``tilt_max`` below 90 deg is convex, so the set and every
  slice are convex, but the sectors' arcs are not polyhedral: a linear program
  (``scipy.optimize.linprog``) over them would need a polygon in place of each arc and
  would not be exact. Instead, for each of ``directions`` unit vectors ``d`` of the slice's
  plane, the support point ``argmax d . w`` subject to the held components and each rotor's
  exact sector (the disc ``N_l^2 + N_v^2 <= n_max^4`` and the two half-planes of the tilt
  limits) is found with ``scipy.optimize.minimize`` (SLSQP). The problem is convex, so the
  local maximum it converges to is the global one; the support points in the order of
  their directions trace the slice's boundary.

Every boundary point comes with the rotor speeds (rad/s) and tilts (rad) that produce it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np

from .. import layout as L
from .. import validation as V
from ..errors import ConfigError
from ..geometry import wrench_matrix
from ..params import ModelOptions, VehicleParams, pack
from .design import hover_wrench

FORCE_PLANES: tuple[tuple[str, str], ...] = (("Fx", "Fy"), ("Fx", "Fz"), ("Fy", "Fz"))
"""The slices of the force set (moment held at the hover moment, zero)."""
MOMENT_PLANES: tuple[tuple[str, str], ...] = (("Mx", "My"), ("Mx", "Mz"), ("My", "Mz"))
"""The slices of the moment set (force held at the hover force)."""
_TOL = 1e-9


@dataclass(frozen=True)
class WrenchSlice:
    """One 2-D slice of the attainable wrench set.

    Attributes:
        axes: the two wrench components that vary (of ``layout.WRENCH_NAMES``).
        held: the full wrench whose other four components the slice holds (the hover
            wrench: N, N m, body FRD).
        boundary: ``(K, 2)`` points on the slice's boundary in counter-clockwise order
            (N or N m): the polygon's vertices (conventional), the distinct support
            points of ``directions`` directions, evenly spaced from the first axis
            (tilt-rotor); ``K`` is 2 for a segment, 1 for a point.
        rotor_speed: ``(K, 4)`` rotor speeds that produce each boundary point, rad/s.
        tilt: ``(K, 4)`` tilts that produce each boundary point, rad.
        normals: ``(K, 6)`` for each boundary point ``b`` a wrench direction ``c`` (1/N,
            1/(N m)) of a supporting hyperplane of the whole attainable set through it:
            ``c . w <= c . b`` for every attainable ``w``, so a wrench with ``c . w > c . b``
            is not attainable (the optimiser's multipliers of the held components).
        method: ``"polytope"`` (exact vertices) or ``"convex program"`` (support points).
    """

    axes: tuple[str, str]
    held: np.ndarray
    boundary: np.ndarray
    rotor_speed: np.ndarray
    tilt: np.ndarray
    normals: np.ndarray
    method: str

    @property
    def hover_point(self) -> np.ndarray:
        """The held (hover) wrench in the slice's two components."""
        return self.held[[L.WRENCH_NAMES.index(a) for a in self.axes]]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: axes, held wrench, boundary, actuators, method."""
        return {"axes": list(self.axes), "held": self.held.tolist(),
                "boundary": self.boundary.tolist(), "rotor_speed": self.rotor_speed.tolist(),
                "tilt": self.tilt.tolist(), "normals": self.normals.tolist(),
                "method": self.method}


@dataclass(frozen=True)
class WrenchSet:
    """The slices of one vehicle's attainable wrench set at hover (:func:`wrench_set`).

    Attributes:
        vehicle: the vehicle's name.  kind: ``"tilt_rotor"`` or ``"conventional"``.
        attitude: the hover attitude, rad (Euler ZYX).  hover: the hover wrench (N, N m).
        force: the slices of ``FORCE_PLANES``.  moment: the slices of ``MOMENT_PLANES``.
    """

    vehicle: str
    kind: str
    attitude: tuple[float, float, float]
    hover: np.ndarray
    force: tuple[WrenchSlice, ...]
    moment: tuple[WrenchSlice, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: every slice's data."""
        return {"vehicle": self.vehicle, "kind": self.kind,
                "attitude_deg": [math.degrees(a) for a in self.attitude],
                "hover": self.hover.tolist(), "force": [s.to_dict() for s in self.force],
                "moment": [s.to_dict() for s in self.moment]}

    def write(self, out_dir: str | Path) -> list[str]:
        """``wrench_set_force.png``, ``wrench_set_moment.png`` and ``wrench_set.json`` in
        ``out_dir`` (created); returns their paths."""
        import json

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = [_plot(self, "force", out / "wrench_set_force.png"),
                 _plot(self, "moment", out / "wrench_set_moment.png")]
        data = out / "wrench_set.json"
        data.write_text(json.dumps(self.to_dict(), indent=1) + "\n")
        return paths + [str(data)]


def _actuators(x: np.ndarray, nmax: float, tilt_max: float) -> tuple[np.ndarray,
                                                                     np.ndarray]:
    """Rotor speeds (rad/s) and tilts (rad) of scaled variables ``x = N / nmax^2``
    (``N_l1, N_v1, ...`` along the first axis), within the limits: the solver meets its
    constraints to about 1e-11, and the tilt of a rotor at (nearly) zero speed, which
    changes nothing, is taken within the tilt limits."""
    xl, xv = x[0::2], x[1::2]
    n = nmax * np.sqrt(np.minimum(np.hypot(xl, xv), 1.0))
    alpha = np.where(n > 0.0, np.arctan2(xl, np.maximum(xv, 0.0)), 0.0)
    return n, np.clip(alpha, -tilt_max, tilt_max)


def _distinct(u: np.ndarray) -> list[int]:
    """Indices of the rows of ``u`` (scaled points) not within 1e-9 of an earlier kept
    one, in order."""
    keep = [0]
    for i in range(1, len(u)):
        if np.min(np.abs(u[keep] - u[i]).max(axis=1)) > 1e-9:
            keep.append(i)
    return keep


def _hull(points: np.ndarray, xs: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray,
                                                                          np.ndarray]:
    """The convex hull of 2-D ``points`` (counter-clockwise) and the ``xs`` rows of its
    vertices; a segment's two ends or a single point when the points are not 2-D."""
    from scipy.spatial import ConvexHull, QhullError

    u = points / scale
    keep = _distinct(u)
    u, points, xs = u[keep], points[keep], xs[keep]
    if len(u) >= 3:
        c = u - u.mean(axis=0)
        if np.linalg.svd(c, compute_uv=False)[1] > 1e-9 * max(1.0, np.abs(c).max()):
            try:
                v = ConvexHull(u).vertices
                return points[v], xs[v]
            except QhullError:
                pass
    if len(u) == 1:
        return points, xs
    c = u - u.mean(axis=0)
    axis = np.linalg.svd(c)[2][0]
    t = c @ axis
    ends = [int(np.argmin(t)), int(np.argmax(t))]
    return points[ends], xs[ends]


def _polytope_slice(B: np.ndarray, free: list[int], held: np.ndarray,
                    scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The slice of ``{B x : x in [0, 1]^4}`` with the rows not in ``free`` held at
    ``held``: its vertices in the ``free`` rows and their ``x``."""
    fixed = [k for k in range(6) if k not in free]
    E, h = B[fixed], held[fixed]
    rows = np.abs(E).max(axis=1) > _TOL * np.abs(B).max()
    if np.any(np.abs(h[~rows]) > _TOL * scale[fixed][~rows]):
        return np.empty((0, 2)), np.empty((0, B.shape[1]))
    E, h = E[rows], h[rows]
    pts, xs = [], []
    n = B.shape[1]
    for choice in product((None, 0.0, 1.0), repeat=n):
        var = [i for i in range(n) if choice[i] is None]
        x = np.array([0.0 if c is None else c for c in choice])
        if var:
            Ev = E[:, var]
            if np.linalg.matrix_rank(Ev) < len(var):
                continue      # not a vertex: the free rotors are not pinned down
            y = np.linalg.lstsq(Ev, h - E @ x, rcond=None)[0]
            x[var] = y
        if np.abs(E @ x - h).max(initial=0.0) > 1e-9 * max(1.0, np.abs(h).max(initial=0.0)):
            continue
        if x.min() < -1e-12 or x.max() > 1.0 + 1e-12:
            continue
        xs.append(np.clip(x, 0.0, 1.0))
        pts.append(B[free] @ xs[-1])
    if not pts:
        return np.empty((0, 2)), np.empty((0, n))
    return _hull(np.array(pts), np.array(xs), scale[free])


def _polytope_normals(B: np.ndarray, free: list[int], held: np.ndarray, pts: np.ndarray,
                      scale: np.ndarray) -> np.ndarray:
    """A supporting hyperplane of ``{B x : x in [0, 1]^4}`` through each vertex ``pts`` of
    its slice: the slice's outward direction ``d`` at the vertex (the mean of its two
    edges' normals; along a segment, its own direction) with the multipliers of the held
    components from the linear program ``max d . B_free x`` (``scipy.optimize.linprog``)."""
    from scipy.optimize import linprog

    fixed = [k for k in range(6) if k not in free]
    E, h = B[fixed] / scale[fixed, None], held[fixed] / scale[fixed]
    F = B[free] / scale[free, None]
    u = pts / scale[free]
    k = len(u)
    out = np.zeros((k, 6))
    for i in range(k):
        if k >= 3:
            e1, e2 = u[i] - u[i - 1], u[(i + 1) % k] - u[i]
            d = np.array([e1[1], -e1[0]]) / np.linalg.norm(e1) + \
                np.array([e2[1], -e2[0]]) / np.linalg.norm(e2)
        elif k == 2:
            d = u[i] - u[1 - i]
        else:
            d = np.array([1.0, 0.0])
        d = d / np.linalg.norm(d)
        res = linprog(-(d @ F), A_eq=E, b_eq=h, bounds=[(0.0, 1.0)] * B.shape[1],
                      method="highs")
        if res.status != 0:
            raise RuntimeError(f"wrench_set: the linear program at vertex {i} of the "
                               f"{'-'.join(L.WRENCH_NAMES[j] for j in free)} slice "
                               f"failed: {res.message}")
        cs = np.zeros(6)
        cs[free] = d
        cs[fixed] = res.eqlin.marginals
        out[i] = cs / scale
    return out


def _convex_slice(A: np.ndarray, free: list[int], held: np.ndarray, tilt_max: float,
                  directions: int, x0: np.ndarray, scale: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Support points of the tilt-rotor's slice (``A``: the 6x8 wrench matrix times
    ``nmax^2``, variables ``x = N / nmax^2``) for ``directions`` directions, their ``x``
    and supporting hyperplanes (``WrenchSlice.normals``); ``x0`` produces ``held`` (a
    feasible start)."""
    from scipy.optimize import minimize

    fixed = [k for k in range(6) if k not in free]
    E = A[fixed] / scale[fixed, None]
    h = held[fixed] / scale[fixed]
    F = A[free] / scale[free, None]
    cons = _constraints(E, h, tilt_max)
    pts, xs, normals = [], [], []
    x = x0.copy()
    for k in range(directions):
        th = 2.0 * math.pi * k / directions
        d = np.array([math.cos(th), math.sin(th)])
        c = d @ F
        for start, ftol in ((x, 1e-10), (x0, 1e-10), (x0, 1e-8)):
            res = minimize(lambda z: -(c @ z), start, jac=lambda z: -c, method="SLSQP",
                           constraints=cons, options={"ftol": ftol, "maxiter": 500})
            if res.success:
                break
        else:
            raise RuntimeError(f"wrench_set: the support point along {th:.4f} rad of the "
                               f"{'-'.join(L.WRENCH_NAMES[j] for j in free)} slice did not "
                               f"converge: {res.message}")
        x = res.x
        xs.append(x.copy())
        pts.append(A[free] @ x)
        # KKT: F^T d + E^T lam is the outward normal of the sectors at x, so x maximises
        # (d, lam) . (A x / scale) over every setting: a supporting hyperplane in 6-D
        cs = np.zeros(6)
        cs[free] = d
        cs[fixed] = res.multipliers[:len(fixed)]
        normals.append(cs / scale)
    pts_a = np.array(pts)
    # on a straight edge's corner several directions give one point: keep it once
    keep = _distinct(pts_a / scale[free])
    return pts_a[keep], np.array(xs)[keep], np.array(normals)[keep]


def _constraints(E: np.ndarray, h: np.ndarray, tilt_max: float) -> list[dict[str, Any]]:
    """SLSQP's constraints: ``E x = h`` and each rotor's sector (variables ``x = N /
    nmax^2``): ``x_v sin(a) -+ x_l cos(a) >= 0`` (``|alpha| <= tilt_max``) and ``1 - x_l^2
    - x_v^2 >= 0`` (``n <= n_max``)."""
    sa, ca = math.sin(tilt_max), math.cos(tilt_max)
    S = np.zeros((8, 8))
    for i in range(4):
        S[2 * i, 2 * i:2 * i + 2] = (-ca, sa)
        S[2 * i + 1, 2 * i:2 * i + 2] = (ca, sa)
    return [{"type": "eq", "fun": lambda x: E @ x - h, "jac": lambda x: E},
            {"type": "ineq", "fun": lambda x: S @ x, "jac": lambda x: S},
            {"type": "ineq", "fun": lambda x: 1.0 - x[0::2] ** 2 - x[1::2] ** 2,
             "jac": _disc_jac}]


def _nearest_setting(A: np.ndarray, w: np.ndarray, tilt_max: float,
                     scale: np.ndarray) -> np.ndarray | None:
    """Scaled variables within the limits that give wrench ``w`` exactly, nearest the
    least-norm solution of ``A x = w``; ``None`` when there are none."""
    from scipy.optimize import minimize

    E, h = A / scale[:, None], w / scale
    xp = np.linalg.lstsq(E, h, rcond=None)[0]
    res = minimize(lambda z: 0.5 * float((z - xp) @ (z - xp)), xp, jac=lambda z: z - xp,
                   method="SLSQP", constraints=_constraints(E, h, tilt_max),
                   options={"ftol": 1e-14, "maxiter": 500})
    x = res.x
    ok = (res.success and np.abs(E @ x - h).max() < 1e-8
          and np.all(x[0::2] ** 2 + x[1::2] ** 2 <= 1.0 + 1e-9))
    return x if ok else None


def _disc_jac(x: np.ndarray) -> np.ndarray:
    J = np.zeros((4, 8))
    for i in range(4):
        J[i, 2 * i:2 * i + 2] = (-2.0 * x[2 * i], -2.0 * x[2 * i + 1])
    return J


def _no_hover(att: tuple[float, ...]) -> ConfigError:
    return ConfigError("wrench_set", "attitude", "the vehicle cannot hover at "
                       f"{[round(math.degrees(a), 6) for a in att]} deg within its limits")


def wrench_set(vehicle: VehicleParams, *, attitude: Any = (0.0, 0.0, 0.0),
               directions: int = 120) -> WrenchSet:
    """The attainable force set (moment held at zero) and moment set (force held at the
    hover force) of ``vehicle`` at the hover ``attitude`` (rad, Euler ZYX; default level),
    as 2-D slices in body axes (FRD) through the hover wrench (module docstring: how).

    ``directions``: support directions per tilt-rotor slice (at least 8). A ``ConfigError``
    when the vehicle cannot hover at that attitude (the hover wrench is not attainable)."""
    src = "wrench_set"
    V.instance(src, "vehicle", vehicle, VehicleParams, "a VehicleParams")
    att = tuple(V.vector(src, "attitude", attitude, 3))
    directions = V.integer(src, "directions", directions, nonneg=True)
    if directions < 8:
        raise ConfigError(src, "directions", f"must be at least 8, got {directions}")
    P = pack(vehicle, ModelOptions())
    nmax2 = vehicle.rotor_speed_max ** 2
    A = wrench_matrix(P) * nmax2
    held = hover_wrench(P, *att)
    tilt_rotor = vehicle.tilt_max > 0.0
    # a scale per component: the largest magnitude any one actuator setting reaches
    scale = np.abs(A).sum(axis=1)
    scale[scale == 0.0] = 1.0
    x0 = np.zeros(8)
    if tilt_rotor:
        # the setting within the limits nearest the least-norm one that gives the hover
        # wrench: the start of every search (none: the vehicle cannot hover there)
        x0 = _nearest_setting(A, held, vehicle.tilt_max, scale)
        if x0 is None:
            raise _no_hover(att)
    slices: dict[str, list[WrenchSlice]] = {"force": [], "moment": []}
    for kind, planes in (("force", FORCE_PLANES), ("moment", MOMENT_PLANES)):
        for axes in planes:
            free = [L.WRENCH_NAMES.index(a) for a in axes]
            if tilt_rotor:
                pts, xs, normals = _convex_slice(A, free, held, vehicle.tilt_max,
                                                 directions, x0, scale)
                method = "convex program"
            else:
                pts, xs8 = _polytope_slice(A[:, 1::2], free, held, scale)
                normals = _polytope_normals(A[:, 1::2], free, held, pts, scale)
                xs = np.zeros((len(xs8), 8))
                xs[:, 1::2] = xs8
                method = "polytope"
            if len(pts) == 0:
                raise _no_hover(att)
            n, alpha = _actuators(xs.T, vehicle.rotor_speed_max, vehicle.tilt_max)
            slices[kind].append(WrenchSlice(axes, held.copy(), np.asarray(pts),
                                            np.asarray(n).T, np.asarray(alpha).T, normals,
                                            method))
    return WrenchSet(vehicle.name, "tilt_rotor" if tilt_rotor else "conventional",
                     att, held, tuple(slices["force"]), tuple(slices["moment"]))  # type: ignore[arg-type]


_UNITS = {"F": "N", "M": "N m"}


def _plot(ws: WrenchSet, kind: str, path: Path) -> str:
    """One PNG of the slices of ``kind`` (``"force"`` or ``"moment"``)."""
    from ..analysis.plots import _plt

    plt = _plt()
    slices = ws.force if kind == "force" else ws.moment
    fig, axs = plt.subplots(1, len(slices), figsize=(4.2 * len(slices), 4.2))
    held = "moment held at the hover moment (0)" if kind == "force" else \
        "force held at the hover force"
    att = ", ".join(f"{math.degrees(a):g}" for a in ws.attitude)
    fig.suptitle(f"{ws.vehicle} ({ws.kind.replace('_', '-')}): attainable {kind} at hover "
                 f"(attitude {att} deg), {held}; body FRD", fontsize=9)
    for ax, s in zip(np.atleast_1d(axs), slices):
        b = s.boundary
        if len(b) >= 3:
            loop = np.vstack([b, b[:1]])
            ax.fill(loop[:, 0], loop[:, 1], alpha=0.25, color="C0")
            ax.plot(loop[:, 0], loop[:, 1], color="C0", lw=1.2, label="attainable")
        elif len(b) == 2:
            ax.plot(b[:, 0], b[:, 1], color="C0", lw=2.5, label="attainable (a segment)")
        else:
            ax.plot(b[:, 0], b[:, 1], "s", color="C0", label="attainable (one point)")
        h = s.hover_point
        ax.plot([h[0]], [h[1]], "x", color="C3", ms=8, mew=2, label="hover")
        u = _UNITS[s.axes[0][0]]
        ax.set_xlabel(f"{s.axes[0]} ({u})")
        ax.set_ylabel(f"{s.axes[1]} ({u})")
        others = [k for k in L.WRENCH_NAMES if k not in s.axes and k[0] == s.axes[0][0]]
        ax.set_title(f"{s.axes[0]}-{s.axes[1]} at {others[0]} = "
                     f"{s.held[L.WRENCH_NAMES.index(others[0])]:.3g} {u}", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)
