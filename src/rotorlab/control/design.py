"""What a scenario's controller is made of, as data: allocation matrix, gains, hover trim,
closed-loop poles and the vehicle parameters (``rotorlab design``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import layout as L
from ..frames import euler_to_rotation
from ..geometry import wrench_matrix
from ..params import vehicle_to_dict
from .allocation import FLAG_NAMES, allocate_tilt, allocation_pinv


def hover_wrench(P: np.ndarray, phi: float = 0.0, theta: float = 0.0,
                 psi: float = 0.0) -> np.ndarray:
    """The body wrench that holds the vehicle still at an attitude (rad): ``[R^T [0, 0,
    -m g]; 0, 0, 0]`` (FRD, N and N m), the weight carried and no moment."""
    R = euler_to_rotation(phi, theta, psi)
    return np.concatenate([R.T @ np.array([0.0, 0.0, -P[L.P_MASS] * P[L.P_G]]),
                           np.zeros(3)])


def hover_trim(P: np.ndarray, phi: float = 0.0, theta: float = 0.0,
               psi: float = 0.0) -> dict[str, Any]:
    """Rotor speeds (rad/s) and tilts (rad) the allocation commands to hold the vehicle
    still at an attitude (rad): ``hover_wrench`` through the allocation, clipped to the
    limits and flagged where it must be (``rotorlab.linear.operating_point.trim`` finds a setting
    within the limits when the allocation's is not, or says why there is none)."""
    w = hover_wrench(P, phi, theta, psi)
    u = np.zeros(L.NU)
    flags = allocate_tilt(w, allocation_pinv(P), P[L.P_NMAX], P[L.P_TILT_MAX], u)
    return {"attitude_deg": [math.degrees(a) for a in (phi, theta, psi)],
            "rotor_speed_rad_s": u[:4].tolist(), "tilt_rad": u[4:].tolist(),
            "flags": [n for b, n in FLAG_NAMES.items() if flags & b]}


def _complex_list(ev: np.ndarray) -> list[list[float]]:
    ev = sorted(ev, key=lambda z: (z.real, z.imag))
    return [[float(z.real), float(z.imag)] for z in ev]


def design_report(scenario: Any) -> dict[str, Any]:
    """The design of a scenario as a JSON-ready dict (see ``rotorlab design --json``).

    ``allocation_matrix``: 6x8, rows body Fx, Fy, Fz, Mx, My, Mz (FRD), columns
    N_l1, N_v1, ..., N_l4, N_v4. The controller's own part comes from its plug-in's
    ``design`` (LQR: ``lqr_gains`` ``position`` and ``attitude`` 3x6, state order per axis
    [error, error rate]). ``closed_loop_poles``: ``[re, im]`` pairs, 1/s.
    """
    sc = scenario
    P = sc.params
    v = sc.vehicle
    out: dict[str, Any] = {"scenario": sc.name, "controller": sc.controller_kind,
                           "allocation_matrix": wrench_matrix(P).tolist(), "lqr_gains": None}
    spec = sc.controller_spec
    own = spec.design(sc.controller, sc) if spec.design is not None else {}
    poles = own.pop("closed_loop_poles", {})
    out.update(own)
    out["closed_loop_poles"] = {k: _complex_list(np.asarray(p)) for k, p in poles.items()}
    att = sc.reference_params[L.RP_ATT0:L.RP_ATT0 + 3]
    out["hover"] = hover_trim(P)
    out["hover_at_reference_attitude"] = hover_trim(P, *att)
    params = vehicle_to_dict(v)
    params["hover_rotor_speed_rad_s"] = v.hover_rotor_speed
    out["params"] = params
    return out
