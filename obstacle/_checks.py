"""Input checks shared by the steady and transient models: ValueError naming the parameter."""

from __future__ import annotations

import numpy as np


def finite(name, x):
    a = np.asarray(x, float)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def positive(name, x):
    a = finite(name, x)
    if np.any(a <= 0):
        raise ValueError(f"{name} must be > 0, got {x!r}" if a.ndim == 0 else f"{name} must be > 0")
    return a


def nonnegative(name, x):
    a = finite(name, x)
    if np.any(a < 0):
        raise ValueError(f"{name} must be >= 0, got {x!r}" if a.ndim == 0 else f"{name} must be >= 0")
    return a


def theta(theta_deg, cl):
    th = float(finite("theta_deg", theta_deg))
    if not th < 90.0:
        raise ValueError(f"theta_deg must be < 90, got {th}")
    if not cl.theta_min_deg < th:
        raise ValueError(f"theta_deg = {th} must exceed closures.theta_min_deg = {cl.theta_min_deg} "
                         "(theta_min < theta, else there is no dead-zone closure)")
    asl = float(cl.alpha_sl0_deg(th))  # paper 4.1 (i), floored at closures.alpha_sl0_min_deg if the set has one
    if not 0.0 < asl <= 90.0:
        floor = ("" if cl.alpha_sl0_min_deg is None else
                 f" (floored at closures.alpha_sl0_min_deg = {cl.alpha_sl0_min_deg:g})")
        hint = "" if cl.alpha_sl0_min_deg is not None or asl > 90.0 else \
            "; a set may give closures.alpha_sl0_min_deg in (0, 90] to floor it"
        raise ValueError(f"closures a, b_deg give alpha_sl0 = {asl} deg{floor} at theta = {th}; "
                         f"need 0 < alpha_sl0 <= 90{hint}")
    return th


def phi(name, x, phi_zm, where=None):
    a = finite(name, x)
    sel = a if where is None else np.broadcast_to(a, np.shape(where))[where]
    if np.any(sel <= 0) or np.any(sel > phi_zm):
        raise ValueError(f"{name} must satisfy 0 < {name} <= phi_zm = {phi_zm}")
    return a


def restitution(e):
    e = float(finite("e", e))
    if not 0.0 <= e < 1.0:
        raise ValueError(f"e must satisfy 0 <= e < 1, got {e}")
    return e


def choice(name, value, options):
    if value not in options:
        raise ValueError(f"{name} must be one of {options}, got {value!r}")
    return value


def times(t):
    t = finite("t", t)
    if t.ndim != 1 or t.size < 2:
        raise ValueError("t must be a 1-D array of at least 2 times")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing (monotonic times)")
    return t
