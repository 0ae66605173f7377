"""wallforce calibrate / crosscheck (issue 6): the fits recover known parameters from synthetic data in the
DEM's own file format, and the committed calibration is reproduced from the committed DEM data."""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import obstacle as ob
from wallforce import calibrate as cb
from wallforce import crosscheck as xc
from wallforce import fits
from wallforce.cli import main

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "cases" / "reference" / "dem"

TRUTH = dict(a=1.1, b_deg=-12.0, theta_min_deg=10.0, phi_zm=0.56, e=0.5, tau_zm=4.0, tau_sl=2.0,
             delta1_deg=14.0, delta2_deg=34.0, beta_p=0.3, L=1.5e-3, beta=1.2)


# ------------------------------------------------------------------------------------------ synthetic DEM
def _write_csv(path, cols):
    keys = list(cols)
    n = len(cols[keys[0]])
    with open(path, "w") as f:
        f.write(",".join(keys) + "\n")
        for i in range(n):
            f.write(",".join(f"{float(cols[k][i]):.9g}" for k in keys) + "\n")


def _run(root, name, summary, ts, dz=None, dz_steady=None):
    d = root / name
    d.mkdir(parents=True)
    (d / "summary.json").write_text(json.dumps(summary))
    _write_csv(d / "timeseries.csv", ts)
    if dz is not None:
        _write_csv(d / "deadzone_t.csv", dz)
    if dz_steady is not None:
        _write_csv(d / "deadzone_steady.csv", dz_steady)


def make_synthetic(root: Path, seed=0, noise=1.0, long_chutes=False):
    """DEM-format runs generated from TRUTH (the model itself for the forces) with known noise levels.

    long_chutes: the wall runs are named as the 500 d chutes (steady_long_<θ>_wall) and short-chute decoys
    (steady_<θ>_wall) with a wrong geometry (α_sl + 6°, a dead zone twice as long) are written beside them;
    the calibration must fit on the long ones only."""
    rng = np.random.default_rng(seed)
    T = TRUTH
    cl = ob.Closures(a=T["a"], b_deg=T["b_deg"], theta_min_deg=T["theta_min_deg"], phi_zm=T["phi_zm"], e=T["e"],
                     tau_zm=T["tau_zm"], tau_sl=T["tau_sl"], name="truth", provisional=False)
    t = np.arange(0.002, 1.5001, 0.002)
    H = h = 0.010
    for th in (18.0, 22.0, 26.0, 30.0):
        for s in (1, 2):
            fr = fits.pouliquen_fr(th, h, T["delta1_deg"], T["delta2_deg"], T["beta_p"], T["L"])
            fr *= 1 + 0.02 * noise * rng.standard_normal()
            u = fr * math.sqrt(9.81 * h * math.cos(math.radians(th)))
            st = {"h_m": h, "u_m_s": u, "phi": 0.54, "phi2d": 0.81, "x_m": 0.1,
                  "beta": T["beta"] + 0.02 * noise * rng.standard_normal(), "steady": True,
                  "u_change_over_window": 0.0}
            summ = {"case": f"steady_{th:g}", "mode": "periodic", "seed": s, "theta_deg": th, "duration_s": 1.5,
                    "steady_from_s": 0.75, "results": {"stations": [st]}}
            _run(root, f"steady_{th:g}_s{s}", summ, {"t_s": t, "FN_N_m": np.full(t.size, np.nan),
                                                     "h0_m": np.full(t.size, h), "u0_m_s": np.full(t.size, u),
                                                     "phi0": np.full(t.size, 0.54)})
            # the wall twin: measured geometry and force
            a_zm = th - T["theta_min_deg"]
            L = H / math.tan(math.radians(a_zm)) * (1 + 0.03 * noise * rng.standard_normal())
            a_sl = T["a"] * th + T["b_deg"] + 0.5 * noise * rng.standard_normal()
            alpha = math.radians(0.5 * (a_zm + T["a"] * th + T["b_deg"]))
            dh = float(fits.delta_h_closure(alpha, T["e"])) * (1 + 0.01 * noise * rng.standard_normal())
            fn = ob.steady_force(h=h, u=u, phi=0.54, theta_deg=th, H=H, rho_p=2450.0, closures=cl,
                                 beta=T["beta"]).FN
            fn_t = fn * (1 + 0.1 * noise * rng.standard_normal(t.size))
            res = {"wall_height_m": H, "wall_x_m": 0.1, "FN_mean_N_m": float(np.mean(fn_t[t >= 1.0])),
                   "L_m": L, "alpha_sl_deg": a_sl, "alpha_zm_deg": a_zm + 0.5 * noise * rng.standard_normal(),
                   "delta_h": dh, "stations": [st]}
            summ = {"case": f"steady_{th:g}_wall", "mode": "periodic", "seed": s, "theta_deg": th,
                    "duration_s": 1.5, "steady_from_s": 1.0, "results": res}
            # the dead-zone top (a triangle on a slow basal layer of 1 grain) and the free surface, as the DEM writes
            x = np.arange(-0.099, 0.0, 0.002)
            b0 = 0.001
            sl = math.tan(math.radians(th - T["theta_min_deg"])) * (1 + 0.03 * noise * rng.standard_normal())
            top = b0 + np.maximum(0.0, H - b0 + sl * x)
            fs = H + dh * h * 0.8 + math.tan(math.radians(a_sl)) * x
            tsd = {"t_s": t, "FN_N_m": fn_t, "h0_m": np.full(t.size, h), "u0_m_s": np.full(t.size, u),
                   "phi0": np.full(t.size, 0.54)}
            if long_chutes:
                summ_l = dict(summ, case=f"steady_long_{th:g}_wall")
                _run(root, f"steady_long_{th:g}_wall_s{s}", summ_l, tsd,
                     dz_steady={"x_rel_wall_m": x, "dead_zone_top_m": top, "free_surface_m": fs})
                top_d = b0 + np.maximum(0.0, H - b0 + 0.5 * sl * x)
                fs_d = fs + math.tan(math.radians(6.0)) * x
                _run(root, f"steady_{th:g}_wall_s{s}", summ, dict(tsd, FN_N_m=2 * fn_t),
                     dz_steady={"x_rel_wall_m": x, "dead_zone_top_m": top_d, "free_surface_m": fs_d})
            else:
                _run(root, f"steady_{th:g}_wall_s{s}", summ, tsd,
                     dz_steady={"x_rel_wall_m": x, "dead_zone_top_m": top, "free_surface_m": fs})
    calib = root / "calib"
    calib.mkdir()
    hs = np.array([3e-3, 5e-3, 8e-3, 12e-3, 20e-3])
    ts_ = fits.pouliquen_theta_stop(hs, T["delta1_deg"], T["delta2_deg"], T["L"])
    _write_csv(calib / "hstop.csv", {"h_m": hs, "theta_stop_deg": ts_ + 0.2 * noise * rng.standard_normal(hs.size),
                                     "seed": np.ones(hs.size)})
    ths = np.repeat([18.0, 22.0, 26.0, 30.0], 2)
    _write_csv(calib / "deadzone_extra.csv",
               {"theta_deg": ths, "seed": np.tile([1, 2], 4),
                "mu_zm": math.tan(math.radians(T["theta_min_deg"])) + 0.01 * noise * rng.standard_normal(8),
                "phi_zm": T["phi_zm"] + 0.005 * noise * rng.standard_normal(8)})
    # avalanches: a hump hydrograph at the wall station, the force of the transient model
    for th in (18.0, 22.0, 32.0):
        for s in (1, 2):
            ta, tp, hm = 0.2, 0.12, 0.012
            tau = np.maximum(t - ta, 0)
            hh = hm * (tau / tp) * np.exp(1 - tau / tp)
            uu = np.where(hh > 0, 0.5 + 2.0 * math.sin(math.radians(th)) * np.exp(-tau / 0.5), 0.0)
            summ = {"case": f"avalanche_{th:g}", "mode": "avalanche", "seed": s, "theta_deg": th, "duration_s": 1.5,
                    "steady_from_s": 1.0, "results": {"stations": [{"x_m": 0.1}, {"x_m": 0.2}]}}
            _run(root, f"avalanche_{th:g}_s{s}", summ,
                 {"t_s": t, "FN_N_m": np.full(t.size, np.nan), "h0_m": hh, "u0_m_s": uu, "phi0": np.full(t.size, 0.54),
                  "h1_m": hh, "u1_m_s": uu, "phi1": np.full(t.size, 0.54)})
            Hw = float(np.max(xc.running_mean(t, hh, 0.05)))
            tt, hs_, us_, ps_ = t, xc.running_mean(t, hh, 0.05), None, None
            q = xc.running_mean(t, hh * uu, 0.05)
            us_ = np.where(hs_ > 1e-6, q / np.where(hs_ > 1e-6, hs_, 1), 0)
            r = ob.transient_force(tt, hs_, us_, np.full(t.size, 0.54), theta_deg=th, H=Hw, rho_p=2450.0,
                                   closures=cl, beta=T["beta"])
            fn = r.FN + 0.002 * noise * np.nanmax(r.FN) * rng.standard_normal(t.size)
            ti = r.t_impact
            tc = np.arange(0.025, 1.5, 0.05)
            tz, tsl = cl.tau_seconds(Hw)
            azm = np.where(tc >= ti, fits.relaxing(tc, ti, math.radians(th - T["theta_min_deg"]), tz), 0.5 * math.pi)
            asl = np.where(tc >= ti, fits.relaxing(tc, ti, math.radians(T["a"] * th + T["b_deg"]), tsl), np.nan)
            asl = asl + math.radians(0.5) * noise * rng.standard_normal(tc.size)
            L = np.where(azm < 0.5 * math.pi - 1e-9, Hw / np.tan(azm), 0.0)
            dz = {"t_s": tc + 0.025, "L_m": L, "alpha_zm_deg": np.degrees(azm), "alpha_sl_deg": np.degrees(asl),
                  "h_wall_m": np.full(tc.size, Hw)}
            summ = {"case": f"avalanche_{th:g}_wall", "mode": "avalanche", "seed": s, "theta_deg": th,
                    "duration_s": 1.5, "steady_from_s": 1.0,
                    "results": {"wall_height_m": Hw, "wall_x_m": 0.2, "stations": [{"x_m": 0.1}, {"x_m": 0.15}]}}
            _run(root, f"avalanche_{th:g}_wall_s{s}", summ,
                 {"t_s": t, "FN_N_m": fn, "FN_avg_N_m": fn, "h0_m": hh, "u0_m_s": uu, "phi0": np.full(t.size, 0.54)},
                 dz)
    return cl


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    root = tmp_path_factory.mktemp("dem_synthetic")
    make_synthetic(root)
    return root, cb.calibrate(root)


def test_long_chutes_are_fitted_and_scored_the_short_ones_are_diagnostics(tmp_path):
    make_synthetic(tmp_path, seed=5, long_chutes=True)
    runs = xc.load_runs(tmp_path)
    assert {r.chute for r in runs if r.kind == "steady_wall"} == {"long", "short"}
    assert all(r.chute == "" for r in runs if r.mode == "avalanche")
    cal = cb.calibrate(tmp_path)
    assert cal.data["steady_geometry_chute"] == "long"
    assert {g["run"][:12] for g in cal.data["steady_geometry"]} == {"steady_long_"}
    # the decoys' 6 deg steeper free surface would move b by ~6 deg: the fit is the truth's (as on the
    # plain synthetic set, within its 4 se)
    f = cal.fits["alpha_sl0"]
    assert abs(f["b_deg"] - TRUTH["b_deg"]) < 4 * f.se["b_deg"]
    assert abs(cal.closures.theta_min_deg - TRUTH["theta_min_deg"]) < 4 * cal.fits["theta_min"].se["theta_min_deg"]
    # the set says where it holds: the fitted slopes, and a floor of alpha_sl0 = the smallest positive
    # per-slope mean of the measured alpha_sl
    assert cal.closures.theta_range_deg == (18.0, 30.0)
    means = cal.data["alpha_sl0_floor"]["per_slope_mean_deg"]
    assert cal.closures.alpha_sl0_min_deg == pytest.approx(min(v for v in means.values() if v > 0))
    st = xc.steady_crosscheck(runs, cal.closures, cal.beta)
    table = xc.summary_table(st, [], [])
    scored = [r for r in table if r["met"] != ""]
    assert scored and all(r["check"] == "steady FN" for r in scored)
    assert len(scored) == 4  # one per slope of the long chutes
    short = [r for r in table if "200 d chute" in r["check"]]
    assert short and all(not math.isfinite(r["target"]) for r in short)


# ------------------------------------------------------------------------------------------ unit fits
def test_linear_and_mean_recover_with_honest_errors():
    rng = np.random.default_rng(1)
    pulls = []
    for _ in range(200):
        x = np.linspace(16, 32, 10)
        y = 1.3 * x - 15 + 0.5 * rng.standard_normal(x.size)
        f = fits.linear_fit(x, y)
        pulls.append((f["a"] - 1.3) / f.se["a"])
    pulls = np.array(pulls)
    # the se describes the scatter of the estimate: pull spread ~ 1 (t-distribution, 8 dof: 1.15)
    assert 0.8 < np.std(pulls) < 1.4
    assert abs(np.mean(pulls)) < 0.3


def test_pouliquen_fit_recovers_parameters_within_their_errors():
    rng = np.random.default_rng(2)
    T = TRUTH
    th = np.repeat([18.0, 20, 22, 24, 26, 28, 30], 2)
    h = np.tile([8e-3, 14e-3], 7)
    fr = fits.pouliquen_fr(th, h, T["delta1_deg"], T["delta2_deg"], T["beta_p"], T["L"])
    hs = np.array([3e-3, 5e-3, 8e-3, 12e-3, 20e-3])
    tst = fits.pouliquen_theta_stop(hs, T["delta1_deg"], T["delta2_deg"], T["L"])
    pulls = {k: [] for k in ("delta1_deg", "delta2_deg", "beta", "L")}
    for _ in range(40):
        sF = 0.03 * fr
        f = fits.fit_pouliquen(th, h, fr + sF * rng.standard_normal(fr.size), sF, stop_h=hs,
                               stop_theta_deg=tst + 0.3 * rng.standard_normal(hs.size), sigma_stop_deg=0.3)
        for k, true in (("delta1_deg", T["delta1_deg"]), ("delta2_deg", T["delta2_deg"]), ("beta", T["beta_p"]),
                        ("L", T["L"])):
            pulls[k].append((f[k] - true) / f.se[k])
    for k, p in pulls.items():
        p = np.array(p)
        assert np.all(np.abs(p) < 4.5), k  # every fit within 4.5 se
        assert 0.5 < np.std(p) < 1.6, k  # and the se is the scatter of the estimate


def test_pouliquen_needs_arrest_data_or_a_fixed_parameter():
    with pytest.raises(ValueError, match="beta/L"):
        fits.fit_pouliquen([20, 24, 28], [0.01] * 3, [0.5, 1.0, 2.0])
    f = fits.fit_pouliquen([20, 24, 28, 30], [0.01] * 4,
                           fits.pouliquen_fr(np.array([20, 24, 28, 30.0]), 0.01, 14, 34, 0.3, 1.5e-3),
                           fix={"beta": 0.3})
    assert f["L"] == pytest.approx(1.5e-3, rel=1e-6)
    assert f["delta1_deg"] == pytest.approx(14, abs=1e-5)


def test_relaxation_fit():
    rng = np.random.default_rng(3)
    t = np.linspace(0, 1, 40)
    y = fits.relaxing(t, 0.1, 0.3, 0.15) + 0.01 * rng.standard_normal(t.size)
    f = fits.fit_relaxation(t, y, 0.1)
    assert abs(f["tau_s"] - 0.15) < 4 * f.se["tau_s"]
    assert abs(f["alpha0_rad"] - 0.3) < 4 * f.se["alpha0_rad"]
    g = fits.fit_relaxation(t, y, 0.1, alpha0_rad=0.3)
    assert abs(g["tau_s"] - 0.15) < 4 * g.se["tau_s"]


def test_delta_h_fit():
    a = np.radians(np.linspace(10, 40, 8))
    dh = fits.delta_h_closure(a, 0.6)
    f = fits.fit_delta_h(a, dh, e_closure=0.5)
    assert f["e"] == pytest.approx(0.6, abs=1e-6)
    assert f.extra["rms_closure"] > 0.01


# ------------------------------------------------------------------------------------------ pipeline
def test_calibration_recovers_synthetic_truth(synthetic):
    root, cal = synthetic
    T = TRUTH
    F = cal.fits
    for fit, key, true in ((F["alpha_sl0"], "a", T["a"]), (F["alpha_sl0"], "b_deg", T["b_deg"]),
                           (F["theta_min"], "theta_min_deg", T["theta_min_deg"]), (F["phi_zm"], "phi_zm", T["phi_zm"]),
                           (F["beta"], "beta", T["beta"]), (F["delta_h"], "e", T["e"]),
                           (F["pouliquen"], "delta1_deg", T["delta1_deg"]),
                           (F["pouliquen"], "delta2_deg", T["delta2_deg"]),
                           (F["pouliquen"], "beta", T["beta_p"]), (F["pouliquen"], "L", T["L"]),
                           (F["tau_sl"], "tau_sl", T["tau_sl"])):
        assert abs(fit[key] - true) < 4 * fit.se[key] + 1e-12, (key, fit[key], fit.se[key])
    # tau_zm: generated without noise on L -> recovered to the fit's accuracy
    assert cal.closures.tau_zm == pytest.approx(T["tau_zm"], rel=0.02)
    # the synthetic DEM force is the model's with c_mu = 1
    assert np.allclose(cal.closures.c_mu, 1.0, atol=0.05)
    assert not cal.provisional


def test_crosscheck_on_synthetic_truth_meets_targets(synthetic):
    root, cal = synthetic
    runs = xc.load_runs(root)
    st = xc.steady_crosscheck(runs, cal.closures, cal.beta)
    for r in st:
        # the force was generated by the model with the truth: the calibrated model is within 3 %
        assert abs(r["rel_err"]) < 0.03, r
    tr, _ = xc.transient_crosscheck(runs, cal.closures, cal.beta)
    for r in tr:
        assert abs(r["peak_rel_err"]) < 0.03 and abs(r["t_peak_rel_err"]) < 0.05, r


def test_command_writes_loadable_sets(tmp_path, synthetic):
    root, _ = synthetic
    out_cl = tmp_path / "x.toml"
    out_rh = tmp_path / "rheology.toml"
    out_rh.write_text('[other]\nlaw = "coulomb"\ndelta_deg = 20.0\n')
    rc = main(["calibrate", "--data", str(root), "--out-closures", str(out_cl), "--out-rheology", str(out_rh),
               "--name", "synth", "--table", str(tmp_path / "t.csv"), "--report", str(tmp_path / "r.json"),
               "--date", "2026-01-01"])
    assert rc == 0
    cl = ob.load_closures(out_cl)
    assert cl.name == "synth" and not cl.provisional
    assert "2026-01-01" in cl.provenance["a"]
    rh = tomllib.loads(out_rh.read_text())
    assert rh["other"]["delta_deg"] == 20.0 and rh["synth"]["law"] == "pouliquen"
    first = out_rh.read_text()
    # a second run replaces the table in place (idempotent)
    assert main(["calibrate", "--data", str(root), "--out-closures", str(out_cl), "--out-rheology", str(out_rh),
                 "--name", "synth", "--table", str(tmp_path / "t.csv"), "--report", str(tmp_path / "r.json"),
                 "--date", "2026-01-01", "--no-crosscheck"]) == 0
    assert out_rh.read_text() == first
    tab = xc.read_csv(tmp_path / "t.csv")
    assert "steady FN" in set(tab["check"])


def test_bad_data_dir_is_a_user_error(tmp_path, capsys):
    assert main(["calibrate", "--data", str(tmp_path / "nope")]) == 2
    assert "no such directory" in capsys.readouterr().err
    assert main(["calibrate", "--data", str(tmp_path)]) == 2


# ------------------------------------------------------------------------------------------ committed data
committed = pytest.mark.skipif(not (ROOT / "obstacle" / "data" / "dem2d.toml").exists()
                               or not (DATA / "calib" / "crosscheck.csv").exists()
                               or not (DATA / "calib" / "calibration.json").exists(),
                               reason="no committed calibration yet")


def _committed_runs():
    return json.loads((DATA / "calib" / "calibration.json").read_text())["runs"]


@committed
def test_committed_closures_are_reproduced_from_committed_data():
    cal = cb.calibrate(DATA, only=_committed_runs())
    shipped = ob.closures("dem2d")
    for k in ("a", "b_deg", "theta_min_deg", "phi_zm", "e", "tau_zm", "tau_sl"):
        assert getattr(cal.closures, k) == pytest.approx(getattr(shipped, k), rel=1e-9, abs=1e-12), k
    assert np.allclose(cal.closures.c_mu, shipped.c_mu, rtol=1e-6)
    assert cal.closures.c_mu_theta_deg == shipped.c_mu_theta_deg
    rh = tomllib.loads((ROOT / "wallforce" / "data" / "rheology.toml").read_text())
    if cal.rheology is not None:
        for k in ("delta1_deg", "delta2_deg", "beta", "L_m"):
            assert cal.rheology[k] == pytest.approx(rh["dem2d"][k], rel=1e-9), k


@committed
def test_committed_model_vs_dem_table_is_reproduced():
    cal = cb.calibrate(DATA, only=_committed_runs())
    table = cb.crosscheck_all(cal)[0]
    ref = xc.read_csv(DATA / "calib" / "crosscheck.csv")
    assert len(table) == len(ref["check"])
    for i, r in enumerate(table):
        assert r["check"].replace(",", ";") == ref["check"][i]
        assert r["theta_deg"] == pytest.approx(ref["theta_deg"][i])
        for k in ("dem", "model", "rel_err"):
            assert r[k] == pytest.approx(ref[k][i], rel=1e-4, abs=1e-9, nan_ok=True), (r["check"], r["theta_deg"], k)


def test_rheology_section_is_replaced_in_place(tmp_path):
    p = tmp_path / "r.toml"
    p.write_text('# head\n[a]\nlaw = "coulomb"\ndelta_deg = 1.0\n\n# about b\n[b]\nlaw = "coulomb"\ndelta_deg = 2.0\n')
    cb.write_rheology_section(p, '[a]\nlaw = "coulomb"\ndelta_deg = 3.0\n', "a")
    d = tomllib.loads(p.read_text())
    assert d["a"]["delta_deg"] == 3.0 and d["b"]["delta_deg"] == 2.0
    assert "# about b" in p.read_text() and p.read_text().startswith("# head")
    cb.write_rheology_section(p, '[c]\nlaw = "coulomb"\ndelta_deg = 4.0\n', "c")
    assert tomllib.loads(p.read_text())["c"]["delta_deg"] == 4.0
    with pytest.raises(Exception):
        cb.write_rheology_section(p, '[c]\nlaw = = 1\n', "c")
    assert tomllib.loads(p.read_text())["c"]["delta_deg"] == 4.0  # a broken section is never written
