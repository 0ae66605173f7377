"""Quantities derived from the DEM runs' time series and summaries, as the models read them: running means
and block standard errors, the steady window, the stations, the grain content a = φh, the incoming flow of
a run at a station (grains conserved), and the bed friction measured under the dead zone.

Conventions (dem/observe.py, dem/regime.py): φ = (2/3) φ_2D (3D-equivalent); a<j>_m = the grain content φh
(exact); h<j>_m = a/φ where the station is dense (φ >= 0.3), else a/φ_ref (dem.regime.depth_from_content).
Series of the old convention (h = area/φ_bulk, no a<j>_m) read the same (dem.regime.station_series).
"""

from __future__ import annotations

import math

import numpy as np

from dem.observe import dead_zone_geometry  # noqa: F401  (the DEM's measurement; re-exported)

from ..errors import UserError

G = 9.81


def running_mean(t, f, window):
    """Centred moving average over a window (s), shrinking at the ends (as dem.observe.running_mean)."""
    t = np.asarray(t, float)
    f = np.asarray(f, float)
    c = np.concatenate([[0.0], np.cumsum(f)])
    lo = np.searchsorted(t, t - 0.5 * window, side="left")
    hi = np.searchsorted(t, t + 0.5 * window, side="right")
    return (c[hi] - c[lo]) / np.maximum(hi - lo, 1)


def block_se(y, n_blocks=8):
    from .fits import block_se as _b

    return _b(y, n_blocks)


def steady_series(run, column):
    """Samples of a time-series column over the run's steady window (t >= steady_from_s)."""
    ts = run.timeseries()
    ok = ts["t_s"] >= run.summary["steady_from_s"]
    return ts[column][ok]


def station_index(run, x_m):
    st = run.results.get("stations", [])
    if not st:
        raise UserError("the run has no station", source=str(run.path))
    return int(np.argmin([abs(s["x_m"] - x_m) for s in st]))


def grain_content(ts, j):
    """(a, ū, φ) of station j of a DEM time series: a = a<j>_m, the grains' (3D-equivalent) volume per unit bed
    area (a series of the old convention: a = h φ, exact there), nan -> 0, and ū (nan -> 0). a is what the DEM
    measures exactly; a depth needs a packing, and where the station holds a dilute cloud (a few saltating
    grains ahead of a front: φ ~ 1e-3) its own φ is not one. So the depths fed to the model or compared with
    Savage-Hutter are a/φ_ref at the φ_ref they are used with (the same grains at that packing)."""
    from dem.regime import station_series

    a = station_series(ts, j, 1e-3)[0]
    u = np.nan_to_num(ts[f"u{j}_m_s"], nan=0.0)
    return a, u, ts[f"phi{j}"]


def incoming_flow(tw, x_m, window, phi_max=None):
    """(t, h, ū, φ) at the station of run tw nearest x_m, smoothed by a running mean over ``window`` (s),
    conserving the grains: the model's ρ̄ h ū is the DEM's grain flux.

    φ: the running mean of the sample's own φ where a/φ (the grains at their own packing) is thicker than 2 mm,
    the median of those φ elsewhere, capped below phi_max (the model needs φ <= φ_zm); h = ⟨a⟩/φ with a = φh
    the grain content (grain_content); ū = ⟨a ū⟩/⟨a⟩ (a thin, noisy front weighs little). (a/φ is the station
    depth of the earlier convention, h = area/φ_bulk: this selection is unchanged by issue 12 item 4, and the
    closures fitted through it (tau_zm, tau_sl) with it. A dilute sample with a/φ > 2 mm keeps its own φ here;
    with the dense reference packing instead (dem.regime.reference_packing) the impact comes 6-32 ms later and
    tau_zm = 3.98, tau_sl = 2.90 instead of 4.35, 3.17 sqrt(H/g): a refit of the shipped closures, not done.)"""
    j = station_index(tw, x_m)
    ts = tw.timeseries()
    t = ts["t_s"]
    a, u, phi = grain_content(ts, j)
    p0 = np.nan_to_num(phi)
    a_s = running_mean(t, a, window)
    q = running_mean(t, a * u, window)
    us = np.where(a_s > 1e-9, q / np.where(a_s > 1e-9, a_s, 1.0), 0.0)
    us = np.maximum(us, 0.0)
    thick = (a > 2e-3 * p0) & np.isfinite(phi) & (p0 > 0)  # a/φ > 2 mm (a product: no rounding of a division)
    med = float(np.median(phi[thick])) if thick.any() else 0.55
    ph = running_mean(t, np.where(thick, phi, med), window)
    if phi_max is not None:
        ph = np.minimum(ph, 0.999 * phi_max)
    return t, a_s / ph, us, ph


def measured_mu_zm(run):
    """The bed friction measured under the dead zone, Σ F_x / Σ(−F_y) on the base grains: under the dead zone
    above the basal layer (``mu_zm_eq``, [x_w − L_eq, x_w]) where the run has it, else under the flood-filled
    zone (``mu_zm``, which at low slopes spans the whole grid)."""
    res = run.results
    v = res.get("mu_zm_eq")
    if v is not None and math.isfinite(v):
        return float(v)
    v = res.get("mu_zm")
    return float(v) if v is not None and math.isfinite(v) else math.nan
