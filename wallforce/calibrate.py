"""``wallforce calibrate``: the closures of the control-volume model and the Pouliquen law of our grains,
fitted on the DEM reference results (issue 6), written with their provenance.

    wallforce calibrate [--data cases/reference/dem] [--out-closures obstacle/data/dem2d.toml]
                        [--out-rheology wallforce/data/rheology.toml] [--name dem2d]
                        [--table DATA/calib/crosscheck.csv] [--report DATA/calib/calibration.json]
                        [--figures DIR] [--date YYYY-MM-DD]

What is fitted, from which runs (the reduced DEM, cases/dem/, run by cases/reference/dem/make.py):

* steady runs with a wall (periodic chute, H = h; the 500 d chutes steady_long_* when present, the 200 d
  ones then only cross-checked): α_sl0 = aθ + b (free-surface angle over the dead zone), its floor
  alpha_sl0_min_deg and the fitted range theta_range_deg; θ_min = θ − α_zm0 with α_zm0 the line fit of the
  dead zone's top above the slow basal layer (dem.observe.dead_zone_geometry; the triangle of its area is
  reported beside it); δh against α = (α_zm + α_sl)/2 compared with 1/(1 − κα), κ = (1 − e)/(π/2) (e = 0.5,
  the DEM's restitution), and the e that fits best; µ̄_zm (compared with tan θ_min) and φ_zm (the dead
  zone's interior in the final states, make.py --packing-only) measured by the runs themselves;
* steady runs without a wall: β = <u²>/<u>² of the velocity profiles; the flowing points (θ, h, Fr) of
  Pouliquen's law Fr = β_P h/h_stop(θ) — plus, if ``calib/hstop.csv`` is present, the arrest angles of
  layers of given depth, which alone separate β_P from L; without them β_P is held at 0.136 (Forterre &
  Pouliquen 2003) and only β_P/L is measured, which is all the Savage–Hutter friction µ(h, Fr) depends on;
* ``calib/deadzone_extra.csv`` (if present and the runs lack their own): µ̄_zm and φ_zm;
* avalanche runs onto the wall: the relaxation times of α_zm(t) = atan(H/L(t)) and α_sl(t) from π/2 at
  impact (the impact time is the model's: the no-wall twin's h at the wall station exceeds 0.05 H) to the
  steady closure values, in units of √(H/g); then c_µ(θ) of µ_fit = c_µ µ_zm(t) fitted on the tail.

Every number is a deterministic function of the committed data: re-running gives the same file up to
the date line (CI checks the values, tests/wallforce/test_calibrate.py).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import math
import subprocess
from pathlib import Path

import numpy as np

import obstacle as ob

from . import crosscheck as xc
from . import fits
from .errors import UserError

__all__ = ["register", "calibrate", "closures_toml", "rheology_section", "write_rheology_section", "Calibration"]

G = 9.81
BETA_P_DEFAULT = 0.136  # Forterre & Pouliquen (2003), used only when no arrest data fix β_P and L apart
E_DEM = 0.5  # restitution of the DEM contacts (dem/data/contact.toml)
PHI_ZM_MIN_GRAINS = 30  # a run's interior dead-zone packing enters phi_zm when it counts this many grains


@dataclasses.dataclass
class Calibration:
    """Everything the fits produced: ``closures`` (an obstacle.Closures), ``rheology`` (dict of the
    Pouliquen set), ``beta`` (velocity-profile coefficient), ``fits`` (name -> Fit), ``data`` (name ->
    table of the points used), ``notes`` (caveats, in words), ``runs`` (names used), ``provisional``."""

    closures: object
    rheology: dict
    beta: float
    beta_se: float
    fits: dict
    data: dict
    notes: list
    runs: list
    provisional: list
    data_dir: str


# ------------------------------------------------------------------------------------------- fits
def _steady_geometry(runs):
    rows = []
    for r in xc.of_kind(runs, "steady_wall"):
        res = r.results
        L_ff, H = res.get("L_m", math.nan), r.H
        a_sl_dem = res.get("alpha_sl_deg", math.nan)
        a_line = res.get("alpha_zm_deg", math.nan)
        dh = res.get("delta_h", math.nan)
        dz = r.path / "deadzone_steady.csv"
        if not dz.exists():
            continue
        d = xc.read_csv(dz)
        gm = xc.dead_zone_geometry(d["x_rel_wall_m"], d["dead_zone_top_m"], d["free_surface_m"], H)
        a_zm, a_sl, L = gm["alpha_zm_deg"], gm["alpha_sl_deg"], gm["L_line_m"]
        if not (math.isfinite(a_zm) and math.isfinite(a_sl)):
            continue
        st = r.station(0)
        hi, ui = st.get("h_m", math.nan), st.get("u_m_s", math.nan)
        fr = ui / math.sqrt(G * hi * math.cos(math.radians(r.theta))) if hi and hi > 0 else math.nan
        rows.append({"Fr_in": fr, "flowing": bool(fr > 0.05), "run": r.name, "theta_deg": r.theta, "seed": r.seed,
                     "H_m": H, "L_m": L, "L_over_H": L / H, "alpha_sl_deg": a_sl, "alpha_zm_deg": a_zm,
                     "L_eq_m": gm["L_eq_m"], "alpha_zm_eq_deg": gm["alpha_zm_eq_deg"],
                     "alpha_sl_eq_deg": gm["alpha_sl_eq_deg"], "basal_layer_m": gm["b_m"],
                     "alpha_zm_dem_line_deg": a_line, "L_floodfill_m": L_ff, "alpha_sl_dem_deg": a_sl_dem,
                     "alpha_zm_floodfill_deg": math.degrees(math.atan2(H, L_ff)) if L_ff and L_ff > 0 else math.nan,
                     "delta_h": dh, "alpha_rad": math.radians(0.5 * (a_zm + a_sl)),
                     "phi_zm": res.get("phi_zm", math.nan), "mu_zm": xc.measured_mu_zm(r), "chute": r.chute,
                     "phi_zm_interior": res.get("phi_zm_interior") or math.nan,
                     "phi_zm_interior_n": int(res.get("phi_zm_interior_n_grains") or 0),
                     "L_truncated": bool(L >= 0.95 * _dz_length(r))})
    return rows


def _dz_length(run):
    try:
        import tomllib

        with open(run.case_file(), "rb") as f:
            m = tomllib.load(f).get("measure", {})
        return float(m.get("dead_zone_length_d", 60.0)) * 1e-3
    except OSError:
        return math.inf


def _is_probe(run):
    return str(run.summary.get("case", "")).startswith("hstop_")


def _probe_points(runs):
    """The h_stop probes of make.py (hstop_h<h>_t<θ>: a layer released from the lattice at θ for 1 s): does
    it stop (ū < 0.1 √(g d) over its last 0.2 s) or flow? A check of the fitted h_stop(θ), not fitted."""
    rows = []
    for r in runs:
        if not _is_probe(r):
            continue
        st = r.station(0)
        h, u = st.get("h_m", math.nan), st.get("u_m_s", math.nan)
        if not (math.isfinite(h) and h > 0):
            continue
        rows.append({"run": r.name, "theta_deg": r.theta, "h_m": h, "u_m_s": u,
                     "stopped": bool(not math.isfinite(u) or abs(u) < 0.1 * math.sqrt(G * 1e-3))})
    return rows


def _flow_points(runs):
    rows = []
    for r in xc.of_kind(runs, "steady"):
        if _is_probe(r) and not r.station(0).get("steady", False):
            continue
        st = r.station(0)
        h, u = st.get("h_m", math.nan), st.get("u_m_s", math.nan)
        if not (math.isfinite(h) and math.isfinite(u) and h > 0):
            continue
        th = math.radians(r.theta)
        fr = u / math.sqrt(G * h * math.cos(th))
        ch = st.get("u_change_over_window", 0.0)
        dudt = st.get("du_dt_m_s2", 0.0)
        dudt = 0.0 if dudt is None or not math.isfinite(dudt) else dudt
        # the depth-averaged momentum balance of a uniform (periodic) layer, dū/dt = g (sin θ − µ cos θ):
        # the friction the layer mobilises, µ = tan θ − (dū/dt)/(g cos θ), is that of a steady flow at θ_eff
        mu = math.tan(th) - dudt / (G * math.cos(th))
        rows.append({"run": r.name, "theta_deg": r.theta, "seed": r.seed, "h_m": h, "u_m_s": u, "Fr": fr,
                     "phi": st.get("phi", math.nan), "beta_profile": st.get("beta", math.nan),
                     "u_change": ch, "du_dt_m_s2": dudt, "mu_eff": mu, "theta_eff_deg": math.degrees(math.atan(mu)),
                     "steady": bool(st.get("steady", abs(ch) < 0.05)), "flowing": fr > 0.05})
    return rows


def _hstop_points(hs):
    """Arrest points (h, θ_stop) of the ramps (calib/hstop.csv), corrected for the ramp's lag.

    A decreasing ramp stops the layer late, at a lower angle: θ_stop(rate) ≈ θ_stop(0) − rate·τ. When the same
    layer (n_mobile, length) was ramped at two rates, τ = Δθ/Δrate; every row is then corrected to rate 0 and
    the rows of one layer are averaged (h and θ). Returns (rows, τ or None)."""
    rows = [dict(zip(hs, vals)) for vals in zip(*hs.values())]
    if "rate_deg_s" not in hs or "n_mobile" not in hs:
        return rows, None
    by = {}
    for r in rows:
        by.setdefault((float(r["n_mobile"]), float(r.get("length_d", 0.0))), []).append(r)
    lags = []
    for g in by.values():
        rates = {float(r["rate_deg_s"]) for r in g}
        if len(rates) >= 2:
            a = np.polyfit([float(r["rate_deg_s"]) for r in g], [float(r["theta_stop_deg"]) for r in g], 1)[0]
            lags.append(-a)
    if not lags:
        return rows, None
    lag = float(np.mean(lags))
    out = []
    for key, g in sorted(by.items()):
        th = [float(r["theta_stop_deg"]) + float(r["rate_deg_s"]) * lag for r in g]
        out.append({"n_mobile": key[0], "length_d": key[1], "h_m": float(np.mean([r["h_m"] for r in g])),
                    "theta_stop_deg": float(np.mean(th)), "theta_stop_raw_deg": [float(r["theta_stop_deg"]) for r in g],
                    "rates_deg_s": [float(r["rate_deg_s"]) for r in g]})
    return out, lag


def calibrate(data_dir=None, e=E_DEM, name="dem2d", only=None) -> Calibration:
    """Run every fit on the DEM results in data_dir (default: cases/reference/dem); ``only``: the names of
    the runs to use (e.g. the ``runs`` of an earlier calibration.json), so that runs added later do not
    change a committed calibration's check."""
    data_dir = Path(data_dir) if data_dir is not None else xc.DEFAULT_DATA
    runs = xc.load_runs(data_dir)
    if only is not None:
        missing = sorted(set(only) - {r.name for r in runs})
        if missing:
            raise UserError(f"runs listed but absent: {', '.join(missing)}", source=str(data_dir))
        runs = [r for r in runs if r.name in set(only)]
    if not runs:
        raise UserError("holds no DEM run (*/summary.json)", source=str(data_dir))
    F, D, notes, prov = {}, {}, [], []

    # --- steady geometry (paper 4.1 (i)-(iii)) -------------------------------------------------
    geo_all = _steady_geometry(runs)
    D["steady_geometry_all"] = geo_all
    # the long chutes (an inflow outside the wall's backwater, the paper's protocol) when there are any
    chute = "long" if any(g["chute"] == "long" and g["flowing"] for g in geo_all) else "short"
    geo = [g for g in geo_all if g["flowing"] and not g["L_truncated"] and g["chute"] == chute]
    D["steady_geometry"] = geo
    D["steady_geometry_chute"] = chute
    if chute == "long":
        notes.append("steady closures fitted on the 500 d chutes (steady_long_*: inflow 250 d upstream of the wall); "
                     "the 200 d chutes are cross-checked as diagnostics only (the backwater fills their period)")
    left = [f"{g['run']} ({'no overflow, Fr = %.2g' % g['Fr_in'] if not g['flowing'] else 'L reaches the end of the dead-zone grid'})"
            for g in geo_all if g not in geo and g["chute"] == chute]
    if left:
        notes.append("steady wall runs left out of the closure fits: " + "; ".join(left))
    if len({g["theta_deg"] for g in geo}) < 2:
        raise UserError("needs steady wall runs (steady_*_wall) at >= 2 slopes for alpha_sl0 = a*theta + b",
                        source=str(data_dir))
    th = np.array([g["theta_deg"] for g in geo])
    F["alpha_sl0"] = fits.fit_alpha_sl0(th, [g["alpha_sl_deg"] for g in geo])
    F["theta_min"] = fits.fit_theta_min(th, [g["alpha_zm_deg"] for g in geo])
    eq = [g["alpha_zm_eq_deg"] for g in geo]
    if all(math.isfinite(v) for v in eq):
        F["theta_min_area"] = fits.fit_theta_min(th, eq)
    dh_ok = [g for g in geo if math.isfinite(g["delta_h"]) and g["delta_h"] > 0]
    if dh_ok:
        F["delta_h"] = fits.fit_delta_h([g["alpha_rad"] for g in dh_ok], [g["delta_h"] for g in dh_ok],
                                        e_closure=e)
    # --- dead-zone friction and packing (calib/deadzone_extra.csv) -----------------------------
    ex = xc.load_extra(data_dir, "deadzone_extra.csv")
    tmin = F["theta_min"]["theta_min_deg"]
    own = [g for g in geo if g["phi_zm"] is not None and math.isfinite(g["phi_zm"])
           and g["mu_zm"] is not None and math.isfinite(g["mu_zm"])]
    if own:  # measured by the DEM runs themselves (dem.observe: dead-zone cells, bed reaction under [x_w - L, x_w])
        D["deadzone_extra"] = [{"theta_deg": g["theta_deg"], "seed": g["seed"], "mu_zm": g["mu_zm"],
                                "phi_zm": g["phi_zm"], "run": g["run"]} for g in own]
        F["mu_zm"] = fits.weighted_mean([g["mu_zm"] for g in own], name="mu_zm")
        F["phi_zm"] = fits.weighted_mean([g["phi_zm"] for g in own], name="phi_zm")
        # the grid's mean over the dead cells includes the part-empty cells at the zone's edges (biased low);
        # the interior packing of the final states (make.py add_packing) is the measurement where it counts
        # enough grains (>= PHI_ZM_MIN_GRAINS per run)
        inner = [g for g in geo if g["phi_zm_interior_n"] >= PHI_ZM_MIN_GRAINS and math.isfinite(g["phi_zm_interior"])]
        if len(inner) >= 2:
            F["phi_zm_grid"] = F["phi_zm"]
            F["phi_zm"] = fits.weighted_mean([g["phi_zm_interior"] for g in inner], name="phi_zm")
            D["phi_zm_interior"] = [{"run": g["run"], "phi_zm_interior": g["phi_zm_interior"],
                                     "n_grains": g["phi_zm_interior_n"], "phi_zm_grid": g["phi_zm"]} for g in inner]
        phi_zm = F["phi_zm"]["phi_zm"]
    elif ex is not None and len(ex["theta_deg"]):
        D["deadzone_extra"] = [dict(zip(ex, vals)) for vals in zip(*ex.values())]
        F["mu_zm"] = fits.weighted_mean(ex["mu_zm"], name="mu_zm")
        F["phi_zm"] = fits.weighted_mean(ex["phi_zm"], name="phi_zm")
        phi_zm = F["phi_zm"]["phi_zm"]
    else:
        flow_phi = [r.station(0).get("phi", math.nan) for r in runs if r.mode != "avalanche"]
        phi_zm = float(np.nanmax(flow_phi))
        prov.append("phi_zm")
        notes.append("no calib/deadzone_extra.csv: phi_zm is the densest flowing bulk fraction measured (a lower "
                     "bound of the dead zone's), and mu_zm is not measured")
    # --- velocity profiles and the Pouliquen law ------------------------------------------------
    fp = _flow_points(runs)
    D["flow_points"] = fp
    steady = [p for p in fp if p["steady"] and p["flowing"]]
    use = [p for p in fp if p["flowing"]]
    unsteady = [p["run"] for p in use if not p["steady"]]
    if unsteady:
        notes.append("not steady over the averaging window (|change of u| >= 5 %): enter the Pouliquen fit at the "
                     "slope theta_eff whose tangent is the friction they mobilise, tan(theta) - (du/dt)/(g cos theta) "
                     f"(uniform-layer momentum balance): {', '.join(unsteady)}")
    stopped = [p["run"] for p in fp if not p["flowing"]]
    if stopped:
        notes.append(f"not flowing (Fr <= 0.05), left out: {', '.join(stopped)}")
    bprof = [p["beta_profile"] for p in (steady or use) if math.isfinite(p["beta_profile"])]
    if bprof:
        F["beta"] = fits.weighted_mean(bprof, name="beta")
        beta, beta_se = F["beta"]["beta"], F["beta"].se["beta"]
    else:
        beta, beta_se = 1.25, math.nan
        prov.append("beta")
        notes.append("no steady flowing profile: beta = 5/4 (Bagnold)")
    D["probes"] = _probe_points(runs)
    hs = xc.load_extra(data_dir, "hstop.csv")
    if len({round(p["theta_eff_deg"], 6) for p in use}) >= 2:
        kw = {}
        if hs is not None and len(hs["h_m"]):
            hs_rows, lag = _hstop_points(hs)
            D["hstop"] = hs_rows
            D["hstop_lag_s"] = lag
            if lag is not None:
                notes.append(f"arrest ramps corrected for their lag: theta_stop(rate 0) = theta_stop(rate) + rate x "
                             f"{lag:.3g} s (the lag measured by the same layer at two rates)")
            kw = dict(stop_h=[q["h_m"] for q in hs_rows], stop_theta_deg=[q["theta_stop_deg"] for q in hs_rows])
        else:
            kw = dict(fix={"beta": BETA_P_DEFAULT})
            notes.append(f"no arrest data (calib/hstop.csv): Pouliquen beta held at {BETA_P_DEFAULT} (Forterre & "
                         "Pouliquen 2003); the flows fix beta/L only, which is all mu(h, Fr) depends on")
        F["pouliquen"] = fits.fit_pouliquen([p["theta_eff_deg"] for p in use], [p["h_m"] for p in use],
                                            [p["Fr"] for p in use], **kw)
        if len({p["theta_deg"] for p in steady}) >= 3 and len(steady) < len(use):
            try:  # the check: steady flows only
                F["pouliquen_steady_only"] = fits.fit_pouliquen([p["theta_deg"] for p in steady],
                                                                [p["h_m"] for p in steady],
                                                                [p["Fr"] for p in steady], **kw)
            except ValueError:
                pass
        pq = F["pouliquen"].values
        for p in D["probes"]:
            th_ = p["theta_deg"]
            if th_ <= pq["delta1_deg"]:
                p["predicted_stopped"] = True
            elif th_ >= pq["delta2_deg"]:
                p["predicted_stopped"] = False
            else:
                p["predicted_stopped"] = bool(p["h_m"] < fits.pouliquen_hstop(th_, pq["delta1_deg"], pq["delta2_deg"],
                                                                              pq["L"]))
            p["agrees"] = p["predicted_stopped"] == p["stopped"]
        rheology = {"law": "pouliquen", "delta1_deg": pq["delta1_deg"], "delta2_deg": pq["delta2_deg"],
                    "beta": pq["beta"], "L_m": pq["L"]}
    else:
        rheology = None
        notes.append("fewer than 2 slopes with steady flowing runs: no Pouliquen fit")
    # --- transient closures -----------------------------------------------------------------
    a, b = F["alpha_sl0"]["a"], F["alpha_sl0"]["b_deg"]
    # where the set holds: the slopes of the fitted runs, and a floor of alpha_sl0 = a theta + b (extrapolated
    # below its data the line crosses zero; a free surface over the dead zone sloping toward the wall is
    # unphysical): the smallest per-slope mean of the measured alpha_sl that is > 0
    per_th = {}
    for g_ in geo:
        per_th.setdefault(g_["theta_deg"], []).append(g_["alpha_sl_deg"])
    pos = sorted((float(np.mean(v)), t_) for t_, v in per_th.items() if np.mean(v) > 0)
    floor, floor_theta = pos[0] if pos else (1.0, math.nan)
    D["alpha_sl0_floor"] = {"value_deg": floor, "theta_deg": floor_theta,
                            "per_slope_mean_deg": {f"{t_:g}": float(np.mean(v)) for t_, v in sorted(per_th.items())}}
    theta_range = (float(th.min()), float(th.max()))
    base = ob.Closures(a=a, b_deg=b, theta_min_deg=tmin, phi_zm=min(phi_zm, 0.999), e=e, tau_zm=3.0,
                       tau_sl=1.5, name=name, provisional=False, alpha_sl0_min_deg=floor,
                       theta_range_deg=theta_range)
    relax = []
    for wr in xc.of_kind(runs, "avalanche_wall"):
        tw = xc.twin_of(runs, wr)
        dz = wr.deadzone_t()
        if tw is None or dz is None or not len(dz["t_s"]):
            continue
        t, h, u, phi = xc.incoming_flow(tw, wr.results["wall_x_m"], xc._window(wr), base.phi_zm)
        hit = np.nonzero(h > 0.05 * wr.H)[0]
        if not hit.size:
            continue
        t_i = float(t[hit[0]])
        win = float(np.median(np.diff(dz["t_s"]))) if len(dz["t_s"]) > 1 else 0.05
        tc = dz["t_s"] - 0.5 * win  # window centres
        # L(t): the dead zone above the slow basal layer where the run has it (dem.observe.dead_zone_geometry:
        # where the line fit of its top meets the basal layer, as the steady theta_min; a window where no such
        # line exists is dropped from the fit, not read as alpha = pi/2); the flood fill (L_m) otherwise, which
        # at low slopes also catches the basal layer
        if "L_line_m" in dz:
            Lt = dz["L_line_m"]
            ok_L = np.isfinite(Lt) & (Lt > 0) & (Lt <= _dz_length(wr))  # beyond the grid: not measured
            a_zm = np.where(ok_L, np.arctan2(wr.H, np.where(ok_L, Lt, 1.0)), np.nan)
        else:
            Lt = dz["L_m"]
            a_zm = np.where(Lt > 0, np.arctan2(wr.H, np.where(Lt > 0, Lt, 1.0)), 0.5 * math.pi)
        a_sl = np.radians(dz["alpha_sl_line_deg"] if "alpha_sl_line_deg" in dz else dz["alpha_sl_deg"])
        rec = {"run": wr.name, "theta_deg": wr.theta, "seed": wr.seed, "H_m": wr.H, "t_impact_s": t_i,
               "sqrt_H_g_s": math.sqrt(wr.H / G)}
        for key, series, a0 in (("zm", a_zm, float(base.alpha_zm0(wr.theta))),
                                ("sl", a_sl, float(xc.in_range(base, wr.theta)[0].alpha_sl0(wr.theta)))):
            try:
                f_fix = fits.fit_relaxation(tc, series, t_i, alpha0_rad=a0)
                f_free = fits.fit_relaxation(tc, series, t_i)
            except ValueError as exc:
                notes.append(f"{wr.name}: no relaxation fit of alpha_{key} ({exc})")
                continue
            rec[f"tau_{key}_s"] = f_fix["tau_s"]
            rec[f"tau_{key}_se_s"] = f_fix.se["tau_s"]
            rec[f"tau_{key}_rms_deg"] = math.degrees(f_fix.rms)
            rec[f"tau_{key}_free_s"] = f_free["tau_s"]
            rec[f"alpha_{key}0_free_deg"] = math.degrees(f_free["alpha0_rad"])
            rec[f"alpha_{key}0_closure_deg"] = math.degrees(a0)
            rec[f"tau_{key}_H"] = f_fix["tau_s"] / rec["sqrt_H_g_s"]
        relax.append(rec)
    D["relaxation"] = relax
    for t_ in sorted({wr.theta for wr in xc.of_kind(runs, "avalanche_wall")}):
        nt = xc.in_range(base, t_)[1]
        if nt:
            notes.append(f"avalanche at {t_:g} deg: {nt}")
    taus = {}
    for key, default in (("zm", 3.0), ("sl", 1.5)):
        v = [r[f"tau_{key}_H"] for r in relax if f"tau_{key}_H" in r]
        if v:
            F[f"tau_{key}"] = fits.weighted_mean(v, name=f"tau_{key}")
            taus[key] = F[f"tau_{key}"][f"tau_{key}"]
        else:
            taus[key] = default
            prov.append(f"tau_{key}")
            notes.append(f"no avalanche wall run with a dead-zone time series: tau_{key} = {default} sqrt(H/g) "
                         "(the provisional value)")
    cl = dataclasses.replace(base, tau_zm=taus["zm"], tau_sl=taus["sl"])
    # --- fitted friction c_mu(theta) on the tails ------------------------------------------
    cm = []
    for wr in xc.of_kind(runs, "avalanche_wall"):
        tw = xc.twin_of(runs, wr)
        if tw is None:
            continue
        c, rms = xc.fit_c_mu(wr, tw, cl, beta)
        cm.append({"run": wr.name, "theta_deg": wr.theta, "seed": wr.seed, "c_mu": c, "rms_N_m": rms})
    D["c_mu"] = cm
    for r in cm:
        r["at_bound"] = bool(r["c_mu"] < 1e-3)
        if r["at_bound"]:
            r["c_mu"] = 0.0  # the minimiser's tolerance: a friction-free tail is still too low
    if any(r["at_bound"] for r in cm):
        notes.append("c_mu at its lower bound 0 for " + ", ".join(r["run"] for r in cm if r["at_bound"]) +
                     ": even without basal friction the model's tail stays below the DEM's")
    if cm:
        ths = sorted({r["theta_deg"] for r in cm})
        cvals = [float(np.mean([r["c_mu"] for r in cm if r["theta_deg"] == t_])) for t_ in ths]
        cl = dataclasses.replace(cl, c_mu=tuple(cvals), c_mu_theta_deg=tuple(float(t_) for t_ in ths))
    else:
        prov.append("c_mu")
    cl = dataclasses.replace(cl, provisional=bool(prov))
    return Calibration(closures=cl, rheology=rheology, beta=beta, beta_se=beta_se, fits=F, data=D, notes=notes,
                       runs=[r.name for r in runs], provisional=prov, data_dir=str(data_dir))


# ------------------------------------------------------------------------------------------- writing
def _q(s):
    """A TOML basic string (JSON's escapes are TOML's)."""
    return json.dumps(str(s), ensure_ascii=False)


def _num(v):
    return repr(float(v)) if math.isfinite(v) else "nan"


def code_version():
    from . import __version__

    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=xc.ROOT, capture_output=True, text=True,
                             timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        rev = ""
    return f"wallforce {__version__}" + (f", git {rev}" if rev else "")


def _seeds(rows):
    by = {}
    for r in rows:
        by.setdefault(r["theta_deg"], set()).add(int(r["seed"]))
    return "; ".join(f"{t:g} deg: seeds {sorted(s)}" for t, s in sorted(by.items()))


def _data_rel(cal):
    p = Path(cal.data_dir).resolve()
    try:
        return str(p.relative_to(xc.ROOT))
    except ValueError:
        return str(p)


def closures_toml(cal: Calibration, date: str, version: str) -> str:
    cl, F, D = cal.closures, cal.fits, cal.data
    src = _data_rel(cal)
    geo = D["steady_geometry"]
    fa, ft = F["alpha_sl0"], F["theta_min"]
    runs_geo = ", ".join(g["run"] for g in geo)
    lines = [
        "# Closure set fitted on our 2D DEM by `wallforce calibrate` (issue 6). Do not edit by hand:",
        f"#   wallforce calibrate --data {src} --name {cl.name}",
        "# Schema: obstacle/data/default.toml.",
        "",
        "[set]",
        f"name = {_q(cl.name)}",
        f"provisional = {'true' if cl.provisional else 'false'}",
        f"description = {_q('Closures calibrated on the reduced 2D DEM (cases/dem, cases/reference/dem): steady periodic chutes with a wall H = h at ' + ', '.join(f'{t:g}' for t in sorted(set(th['theta_deg'] for th in geo))) + ' deg and avalanches onto a wall H = h_max' + ('; PROVISIONAL parts: ' + ', '.join(cal.provisional) if cal.provisional else ''))}",
        f"source = {_q(f'{src} (DEM runs: {len(cal.runs)}), fitted {date} with {version}')}",
        "",
    ]

    def param(key, value, unit, prov, extra=None):
        lines.extend([f"[parameters.{key}]", f"value = {value}"])
        if extra:
            lines.extend(extra)
        lines.extend([f"unit = {_q(unit)}", f"provenance = {_q(prov)}", ""])

    res_a = f"rms residual {fa.rms:.3g} deg over n = {fa.n} runs"
    param("a", _num(cl.a), "1",
          f"Slope of alpha_sl0 = a*theta + b (paper 4.1 (i)), weighted least squares of the measured free-surface "
          f"angle over the dead zone (line fit of the free surface of deadzone_steady.csv over [x_w - L, x_w], L where the "
          f"dead zone's surface line meets the basal layer; dem.observe.dead_zone_geometry) of the steady wall runs "
          f"{runs_geo} ({_seeds(geo)}): a = {fa['a']:.4g} +- {fa.se['a']:.2g} (se), {res_a}. Fitted {date}, {version}.")
    param("b_deg", _num(cl.b_deg), "deg",
          f"Offset of alpha_sl0 = a*theta + b, same fit: b = {fa['b_deg']:.4g} +- {fa.se['b_deg']:.2g} deg (se), "
          f"cov(a, b) = {fa.cov[0, 1]:.3g}; {res_a}.")
    tl = F.get("theta_min_area")
    line_txt = (f" The triangle of the dead zone's measured area (L_eq = 2A/(H - b), alpha_zm = atan(H/L_eq)) gives "
                f"theta_min = {tl['theta_min_deg']:.3g} +- {tl.se['theta_min_deg']:.2g} deg instead: the measured dead "
                f"zone is concave (steep at the wall, a thin tail), not a triangle." if tl else "")
    slope_txt = (f" Constancy check: slope of theta - alpha_zm against theta = {ft.extra['slope']:.3g} +- "
                 f"{ft.extra['slope_se']:.2g} (the closure says 0)." if "slope" in ft.extra else "")
    mu_txt = ""
    if "mu_zm" in F:
        fm = F["mu_zm"]
        mu_txt = (f" Measured bed friction under the dead zone mu_zm = {fm['mu_zm']:.3g} +- {fm.se['mu_zm']:.2g} "
                  f"(n = {fm.n}; sum of the x forces over the sum of the normal forces the grains exert on the base grains "
                  f"under [x_w - L, x_w]) against tan(theta_min) = "
                  f"{math.tan(math.radians(cl.theta_min_deg)):.3g} (closure (iv)).")
    fl = D["alpha_sl0_floor"]
    param("alpha_sl0_min_deg", _num(cl.alpha_sl0_min_deg), "deg",
          f"Floor of the free-surface closure, alpha_sl0 = max(a*theta + b, alpha_sl0_min) (paper 4.1 (i) extended): "
          f"the line fitted above crosses zero at theta = {-cl.b_deg / cl.a:.3g} deg, below its data, and a free "
          f"surface over the dead zone sloping toward the wall (alpha_sl < 0) is unphysical for the backwater over a "
          f"dead zone. The floor is the smallest per-slope mean of the measured alpha_sl that is > 0 (at "
          f"{fl['theta_deg']:g} deg); per-slope means: "
          + ", ".join(f"{k} deg: {v:.3g}" for k, v in fl["per_slope_mean_deg"].items()) + ".")
    lo, hi = cl.theta_range_deg
    lines.extend(["[parameters.theta_range_deg]", f"value = [{_num(lo)}, {_num(hi)}]", 'unit = "deg"',
                  "provenance = " + _q(f"The slopes of the steady wall runs the set was fitted on ({runs_geo}); "
                                       "outside them the model computes and flags its result."), ""])
    param("theta_min_deg", _num(cl.theta_min_deg), "deg",
          f"Dead-zone surface angle to the horizontal, theta_min = theta - alpha_zm0 (paper 4.1 (iii): 'the mean angle "
          f"of the dead zone with the horizontal'), alpha_zm0 the line fit of the dead zone's top (deadzone_steady.csv) "
          f"over the columns above the slow basal layer (dem.observe.dead_zone_geometry); mean over "
          f"the steady wall runs: {ft['theta_min_deg']:.4g} +- {ft.se['theta_min_deg']:.2g} deg (se), rms "
          f"{ft.rms:.3g} deg, n = {ft.n}.{slope_txt}{line_txt}{mu_txt}")
    if "phi_zm" in F and "phi_zm_grid" in F:
        fz, fg = F["phi_zm"], F["phi_zm_grid"]
        per = ", ".join(f"{q['run']}: {q['phi_zm_interior']:.3g} ({q['n_grains']} grains)" for q in D["phi_zm_interior"])
        pz = (f"Volume fraction in the dead zone (eq 12), 3D-equivalent convention phi = (2/3) phi_2D of the DEM "
              f"(dem/observe.py): the interior of the dead zone (1 d inside its top, foot and basal layer) in the final "
              f"state of each steady wall run (dem.observe.dead_zone_packing; cases/reference/dem/make.py "
              f"--packing-only), mean over the runs counting >= {PHI_ZM_MIN_GRAINS} grains: {fz['phi_zm']:.4g} +- "
              f"{fz.se['phi_zm']:.2g} (se), n = {fz.n} ({per}). The time-averaged grid's mean over the dead cells, "
              f"{fg['phi_zm']:.4g} +- {fg.se['phi_zm']:.2g}, is lower: it includes the part-empty cells at the zone's "
              f"edges.")
    elif "phi_zm" in F:
        fz = F["phi_zm"]
        pz = (f"Volume fraction in the dead zone (eq 12), 3D-equivalent convention phi = (2/3) phi_2D of the DEM "
              f"(dem/observe.py): mean over the dead-zone cells (time-averaged grid, mean speed below the threshold) of "
              f"the steady wall runs: {fz['phi_zm']:.4g} +- {fz.se['phi_zm']:.2g} (se), n = {fz.n}.")
    else:
        pz = ("NOT MEASURED (no calib/deadzone_extra.csv): the densest flowing bulk fraction of the steady runs, "
              "a lower bound of the dead zone's; 3D-equivalent convention phi = (2/3) phi_2D.")
    param("phi_zm", _num(cl.phi_zm), "1", pz)
    fd = F.get("delta_h")
    dtxt = (f" Check against the DEM (delta_h = h_e/h at the wall vs alpha = (alpha_zm + alpha_sl)/2 measured): "
            f"rms of delta_h - 1/(1 - kappa alpha) = {fd.extra['rms_closure']:.3g} ({100 * fd.extra['rel_rms_closure']:.1f} %) "
            f"with e = {cl.e:g}; the e that fits best is {fd['e']:.3g} +- {fd.se['e']:.2g} (n = {fd.n})." if fd else "")
    param("e", _num(cl.e), "1",
          f"Restitution in kappa = (1 - e)/(pi/2), delta_u = 1 - kappa*alpha0 = 1/delta_h (paper 4.1 (ii)): the DEM "
          f"contact value e = {cl.e:g} (dem/data/contact.toml), as the paper does.{dtxt}")
    rel = D["relaxation"]
    for key, long in (("zm", "alpha_zm(t) = atan(H/L(t))"), ("sl", "alpha_sl(t)")):
        if f"tau_{key}" in F:
            f_ = F[f"tau_{key}"]
            per = "; ".join(f"{r['run']}: {r[f'tau_{key}_s']:.3g} s = {r[f'tau_{key}_H']:.3g} sqrt(H/g), rms "
                            f"{r[f'tau_{key}_rms_deg']:.2g} deg (alpha0 free: tau {r[f'tau_{key}_free_s']:.3g} s, "
                            f"alpha0 {r[f'alpha_{key}0_free_deg']:.3g} vs closure {r[f'alpha_{key}0_closure_deg']:.3g} deg)"
                            for r in rel if f"tau_{key}_H" in r)
            txt = (f"Relaxation time of {long} from pi/2 at impact to the steady closure value (paper 4.1, "
                   f"exponential), least squares on the dead-zone windows of the avalanche wall runs, in units of "
                   f"sqrt(H/g): mean {f_[f'tau_{key}']:.3g} +- {f_.se[f'tau_{key}']:.2g} (n = {f_.n}). Per run: {per}.")
        else:
            txt = "NOT MEASURED (no avalanche wall run with a dead-zone time series): the provisional value."
        param(f"tau_{key}", _num(getattr(cl, f"tau_{key}")), "sqrt(H/g)", txt)
    cm = D["c_mu"]
    if cm:
        per = "; ".join(f"{r['run']}: {r['c_mu']:.3g} (rms {r['rms_N_m']:.3g} N/m)" for r in cm)
        txt = (f"Fitted-friction factor mu_fit = c_mu*mu_zm(t) (paper 4.2.2), least squares of the transient model "
               f"(this set, beta = {cal.beta:.3g}) against the DEM running-mean FN(t) after the DEM peak, per "
               f"avalanche run, mean over seeds per slope: {per}. Used only with mu_fit=True.")
    else:
        txt = "NOT MEASURED (no avalanche wall run): 1 (the unfitted model)."
    lines.extend(["[parameters.c_mu]", f"value = [{', '.join(_num(v) for v in cl.c_mu)}]",
                  f"theta_deg = [{', '.join(_num(v) for v in cl.c_mu_theta_deg)}]", 'unit = "1"',
                  f"provenance = {_q(txt)}", ""])
    if cal.notes:
        lines.append("# Notes of the calibration:")
        lines.extend(f"#   - {n}" for n in cal.notes)
    return "\n".join(lines).rstrip() + "\n"


def rheology_section(cal: Calibration, name: str, date: str, version: str) -> str:
    r = cal.rheology
    f = cal.fits["pouliquen"]
    fp = [p for p in cal.data["flow_points"] if p["flowing"]]
    n_unsteady = sum(1 for p in fp if not p["steady"])
    src = _data_rel(cal)
    se = {k: f.se.get(k, 0.0) for k in ("delta1_deg", "delta2_deg", "beta", "L")}
    stop = cal.data.get("hstop")
    how = (f"{len(stop)} arrest angles of layers of given depth (calib/hstop.csv: slow decreasing-angle ramps of "
           f"periodic chutes, calib/README.md)" if stop else
           f"no arrest data: beta held at {BETA_P_DEFAULT} (Forterre & Pouliquen 2003), so L carries the measured "
           "beta/L; mu(h, Fr) of the Savage-Hutter friction depends on beta/L only")
    fixed = f.extra.get("fixed", [])
    prov = (f"Fitted by `wallforce calibrate --data {src}` on {date} with {version} (issue 6): Pouliquen's steady "
            f"uniform flow rule Fr = beta h/h_stop(theta), h_stop = L (tan d2 - tan theta)/(tan theta - tan d1), "
            f"scipy.optimize.least_squares on {len(fp)} periodic chute flows without a wall "
            f"({n_unsteady} of them not yet steady, entered at theta_eff = atan(tan theta - (du/dt)/(g cos theta))) "
            f"({_seeds(fp)}; h = {min(p['h_m'] for p in fp) * 1e3:.3g}-{max(p['h_m'] for p in fp) * 1e3:.3g} mm) and "
            f"{how}. delta1 = {r['delta1_deg']:.4g} +- {se['delta1_deg']:.2g} deg, delta2 = {r['delta2_deg']:.4g} +- "
            f"{se['delta2_deg']:.2g} deg, beta = {r['beta']:.4g}" + ("" if "beta" in fixed else f" +- {se['beta']:.2g}")
            + f", L = {r['L_m'] * 1e3:.4g} +- {se['L'] * 1e3:.2g} mm (se); rms residual of Fr {f.extra['rms_Fr']:.3g} "
            f"({100 * f.extra['rel_rms_Fr']:.1f} %)"
            + (f", of the arrest angles {f.extra['rms_stop_deg']:.3g} deg" if "rms_stop_deg" in f.extra else "")
            + (f"; at a bound of the fit: {', '.join(f.extra['at_bound'])}" if f.extra.get("at_bound") else "")
            + ". Grains: the DEM's (d = 1 mm +- 10 %, 2450 kg/m3, mu = 0.5, e = 0.5), 2D.")
    lines = [f"[{name}]", 'law = "pouliquen"', f"delta1_deg = {_num(r['delta1_deg'])}",
             f"delta2_deg = {_num(r['delta2_deg'])}", f"beta = {_num(r['beta'])}", f"L_m = {_num(r['L_m'])}",
             f"provisional = {'true' if 'beta' in fixed and not stop else 'false'}",
             f"provenance = {_q(prov)}"]
    return "\n".join(lines) + "\n"


def write_rheology_section(path, section: str, name: str) -> None:
    """Replace the table [name] of a TOML file by ``section`` (append it if absent; create the file)."""
    path = Path(path)
    text = path.read_text(encoding="utf-8") if path.exists() else ""
    lines = text.splitlines(keepends=True)
    start = next((i for i, ln in enumerate(lines) if ln.strip() == f"[{name}]"), None)
    if start is None:
        sep = "" if not text or text.endswith("\n\n") else ("\n" if text.endswith("\n") else "\n\n")
        new = text + sep + section
    else:
        end = len(lines)
        for i in range(start + 1, len(lines)):
            s = lines[i].lstrip()
            if s.startswith("[") and not s.startswith("[["):
                end = i
                break
        # keep the comment/blank lines that belong to the next table
        while end > start + 1 and (lines[end - 1].strip() == "" or lines[end - 1].lstrip().startswith("#")):
            end -= 1
        tail = "".join(lines[end:])
        new = "".join(lines[:start]) + section + ("\n" + tail.lstrip("\n") if tail.strip() else "")
    import tomllib

    try:
        tomllib.loads(new)
    except tomllib.TOMLDecodeError as e:  # never leave a broken file
        raise UserError(f"writing [{name}] would make invalid TOML: {e}", source=str(path)) from None
    path.write_text(new, encoding="utf-8")


def report_json(cal: Calibration) -> dict:
    def fitd(f):
        return {"values": f.values, "se": f.se, "rms": f.rms, "n": f.n, "chi2_red": f.chi2_red,
                "extra": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in f.extra.items()}}

    return {"closures": {k: getattr(cal.closures, k) for k in ("a", "b_deg", "theta_min_deg", "phi_zm", "e",
                                                                "tau_zm", "tau_sl", "c_mu", "c_mu_theta_deg",
                                                                "alpha_sl0_min_deg", "theta_range_deg")},
            "beta": cal.beta, "beta_se": cal.beta_se, "rheology": cal.rheology,
            "fits": {k: fitd(v) for k, v in cal.fits.items()}, "data": cal.data, "notes": cal.notes,
            "runs": cal.runs, "provisional": cal.provisional}


def crosscheck_all(cal: Calibration, runs=None):
    """(table, steady_rows, transient_rows, transient_curves, sh_rows, sh_curves) on the calibration's runs."""
    if runs is None:
        runs = [r for r in xc.load_runs(cal.data_dir) if r.name in set(cal.runs)]
    cl = cal.closures
    st = xc.steady_crosscheck(runs, cl, cal.beta)
    c_tab = dict(zip(cl.c_mu_theta_deg, cl.c_mu)) if "c_mu" not in cal.provisional else None
    tr, trc = xc.transient_crosscheck(runs, cl, cal.beta, c_mu_table=c_tab)
    shr, shc = ([], [])
    if cal.rheology is not None:
        shr, shc = xc.sh_crosscheck(runs, cal.rheology, cl, cal.beta)
    table = xc.summary_table(st, tr, shr)
    return table, st, tr, trc, shr, shc


# ------------------------------------------------------------------------------------------- command
def _cmd(args) -> int:
    name = args.name
    if not name.replace("_", "").isalnum():
        raise UserError(f"must be letters, digits and '_' (got {name!r})", source="--name")
    date = args.date or _dt.datetime.now(_dt.timezone.utc).date().isoformat()
    data = Path(args.data) if args.data else xc.DEFAULT_DATA
    only = None
    if args.runs_from:
        try:
            only = json.loads(Path(args.runs_from).read_text())["runs"]
        except (OSError, ValueError, KeyError) as e:
            raise UserError(f"cannot read its 'runs': {e}", source=args.runs_from) from None
    cal = calibrate(data, name=name, only=only)
    version = code_version()
    out_cl = Path(args.out_closures) if args.out_closures else xc.ROOT / "obstacle" / "data" / f"{name}.toml"
    text = closures_toml(cal, date, version)
    ob.load_closures(text, is_text=True)  # must parse back
    out_cl.parent.mkdir(parents=True, exist_ok=True)
    out_cl.write_text(text, encoding="utf-8")
    print(f"closures {name}: a = {cal.closures.a:.4g}, b = {cal.closures.b_deg:.4g} deg, theta_min = "
          f"{cal.closures.theta_min_deg:.4g} deg, phi_zm = {cal.closures.phi_zm:.4g}, tau_zm = {cal.closures.tau_zm:.3g}, "
          f"tau_sl = {cal.closures.tau_sl:.3g} sqrt(H/g), c_mu = {[round(float(c), 3) for c in cal.closures.c_mu]} -> {out_cl}")
    if cal.rheology is not None:
        out_rh = Path(args.out_rheology) if args.out_rheology else xc.ROOT / "wallforce" / "data" / "rheology.toml"
        write_rheology_section(out_rh, rheology_section(cal, name, date, version), name)
        r = cal.rheology
        print(f"rheology [{name}]: delta1 = {r['delta1_deg']:.4g} deg, delta2 = {r['delta2_deg']:.4g} deg, beta = "
              f"{r['beta']:.4g}, L = {r['L_m'] * 1e3:.4g} mm -> {out_rh}")
    print(f"beta (velocity profiles) = {cal.beta:.4g} +- {cal.beta_se:.2g}")
    for n in cal.notes:
        print(f"note: {n}")
    rep = Path(args.report) if args.report else data / "calib" / "calibration.json"
    rep.parent.mkdir(parents=True, exist_ok=True)
    rep.write_text(json.dumps(report_json(cal), indent=1, default=_json_default) + "\n")
    if not args.no_crosscheck:
        table, st, tr, trc, shr, shc = crosscheck_all(cal)
        tab = Path(args.table) if args.table else data / "calib" / "crosscheck.csv"
        xc.write_csv(tab, table, list(xc.TABLE_KEYS))
        xc.write_csv(tab.with_name("crosscheck_steady.csv"), st)
        xc.write_csv(tab.with_name("crosscheck_transient.csv"), tr)
        if shr:
            xc.write_csv(tab.with_name("crosscheck_sh.csv"), shr)
        for r in table:
            print(f"{r['check']:28s} {r['theta_deg']:5g} deg  DEM {r['dem']:.4g}  model {r['model']:.4g}  "
                  f"{100 * r['rel_err']:+6.1f} %" + (f"  (target {100 * r['target']:.0f} %: "
                                                    f"{'met' if r['met'] else 'MISSED'})" if r['met'] != '' else ""))
        if args.figures:
            xc.all_figures(cal, st, tr, trc, shr, shc, Path(args.figures))
        if args.markdown:
            Path(args.markdown).write_text(xc.markdown(cal, table, st, tr, shr), encoding="utf-8")
    return 0


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o))
