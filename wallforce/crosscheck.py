"""Model against DEM (issue 6): the control-volume model and the Savage–Hutter flow checked on our DEM.

Data: the compact DEM reference results of ``cases/reference/dem/`` (one directory ``<case>_s<seed>/`` per
run, the files of ``wallforce dem``; written by ``cases/reference/dem/make.py``), and the extra
measurements of ``cases/reference/dem/calib/`` (README.md there).

Checks (targets of issue 6):

* steady (Fig. 5 analogue): the model's FN at every steady slope, with the incoming h, ū, φ measured at the
  wall run's station, against the DEM's time-averaged FN — target 10 %; with the paper's ablations
  (FT_d = 0, δh = 1, β = 1), the printed eq 13, the momentum sign of FT_d, and the model fed with the
  run's own measured geometry (α_sl, L) to separate the closures' error from the model's;
* transient (Fig. 6 analogue): FN(t) of the avalanches with the incoming flow of the no-wall twin at the
  wall station, against the DEM's running-mean FN(t): peak value (target 15 %) and time (20 %), tail,
  and the fitted friction µ_fit = c_µ µ_zm(t) where the tail needs it;
* Savage–Hutter (calibrated Pouliquen law, reservoir release of the DEM's geometry) against the DEM
  stations: h and ū at the wall station over the body of the avalanche (h > h_max/2) — target 15 %;
* the chain release → Savage–Hutter → model against the DEM wall force.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import obstacle as ob
from dem.observe import dead_zone_geometry  # noqa: F401  (the DEM's measurement; re-exported)

from .errors import UserError

G = 9.81
RHO_P = 2450.0
#: repository root and the committed reference data
ROOT = Path(__file__).resolve().parents[1]
DEFAULT_DATA = ROOT / "cases" / "reference" / "dem"

TARGETS = {"steady_FN": 0.10, "peak_FN": 0.15, "peak_time": 0.20, "sh_h": 0.15, "sh_u": 0.15}


# =========================================================================================== data
def read_csv(path) -> dict:
    """A CSV with a header line -> {column: float array} ('nan' allowed; non-numeric columns kept as str)."""
    path = Path(path)
    with open(path) as f:
        keys = f.readline().strip().split(",")
        rows = [line.rstrip("\n").split(",") for line in f if line.strip()]
    out = {}
    for j, k in enumerate(keys):
        col = [r[j] if j < len(r) else "nan" for r in rows]
        try:
            out[k] = np.array([float(v) for v in col])
        except ValueError:
            out[k] = np.array(col, dtype=object)
    return out


@dataclass
class Run:
    """One DEM run (a directory with summary.json); time series are read on demand."""

    name: str
    path: Path
    summary: dict

    @property
    def results(self) -> dict:
        return self.summary.get("results", {})

    @property
    def theta(self) -> float:
        return float(self.summary["theta_deg"])

    @property
    def seed(self) -> int:
        return int(self.summary["seed"])

    @property
    def mode(self) -> str:
        return self.summary["mode"]

    @property
    def wall(self) -> bool:
        return "wall_x_m" in self.results

    @property
    def kind(self) -> str:
        """'steady' | 'steady_wall' | 'avalanche' | 'avalanche_wall'."""
        return ("avalanche" if self.mode == "avalanche" else "steady") + ("_wall" if self.wall else "")

    @property
    def chute(self) -> str:
        """Steady runs: 'long' (the 500 d chutes of steady_long_*: inflow measured 250 d upstream, outside the
        wall's backwater) or 'short' (the 200 d chutes: the backwater fills the period); '' otherwise."""
        if self.mode == "avalanche":
            return ""
        return "long" if str(self.summary.get("case", "")).startswith("steady_long_") else "short"

    @property
    def H(self) -> float:
        return float(self.results.get("wall_height_m", math.nan))

    def station(self, j=0) -> dict:
        st = self.results.get("stations", [])
        return st[j] if j < len(st) else {}

    def timeseries(self) -> dict:
        return read_csv(self.path / "timeseries.csv")

    def deadzone_t(self):
        p = self.path / "deadzone_t.csv"
        return read_csv(p) if p.exists() else None

    def case_file(self) -> Path:
        """The run's case file: cases/dem/<case>.toml, or calib/cases/<case>.toml for the calibration runs."""
        own = self.path.parent.parent / "cases" / f"{self.summary['case']}.toml"
        if self.path.parent.name == "runs" and own.exists():
            return own
        return ROOT / "cases" / "dem" / f"{self.summary['case']}.toml"


def load_runs(data_dir) -> list:
    """Every run directory (``*/summary.json``) directly under data_dir, sorted by name."""
    d = Path(data_dir)
    if not d.is_dir():
        raise UserError("no such directory (the DEM reference data, e.g. cases/reference/dem)", source=str(d))
    runs = []
    for p in sorted(d.glob("*/summary.json")) + sorted(d.glob("calib/runs/*/summary.json")):
        try:
            s = json.loads(p.read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise UserError(f"cannot read: {e}", source=str(p)) from None
        for k in ("theta_deg", "seed", "mode", "results"):
            if k not in s:
                raise UserError(f"missing key {k!r} (not a 'wallforce dem' summary)", source=str(p))
        if not (p.parent / "timeseries.csv").exists():
            raise UserError("timeseries.csv is missing beside summary.json", source=str(p.parent))
        runs.append(Run(name=p.parent.name, path=p.parent, summary=s))
    return runs


def load_extra(data_dir, name):
    """calib/<name> as a column dict, or None if absent."""
    p = Path(data_dir) / "calib" / name
    return read_csv(p) if p.exists() else None


def twin_of(runs, run):
    """The no-wall run of the same mode, chute, slope and seed (None if absent)."""
    for r in runs:
        if (r.mode == run.mode and r.chute == run.chute and not r.wall and r.theta == run.theta
                and r.seed == run.seed):
            return r
    return None


def of_kind(runs, kind):
    return [r for r in runs if r.kind == kind]


# =========================================================================================== helpers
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
    """(a, ū, φ) of station j of a DEM time series: a = φ h, the grains' (3D-equivalent) volume per unit bed
    area, nan -> 0, and ū (nan -> 0). a is what the DEM measures exactly; h = a/φ_bulk is not, where the
    station holds a dilute cloud (a few saltating grains ahead of a front give φ_bulk ~ 1e-4 and h of metres).
    So the depths fed to the model or compared with Savage-Hutter are a/φ_ref at the φ_ref they are used with
    (the same grains at that packing)."""
    h = np.nan_to_num(ts[f"h{j}_m"], nan=0.0)
    phi = ts[f"phi{j}"]
    a = np.where(np.isfinite(phi), h * np.nan_to_num(phi), 0.0)
    u = np.nan_to_num(ts[f"u{j}_m_s"], nan=0.0)
    return a, u, phi


def incoming_flow(tw, x_m, window, phi_max=None):
    """(t, h, ū, φ) at the station of run tw nearest x_m, smoothed by a running mean over ``window`` (s),
    conserving the grains: the model's ρ̄ h ū is the DEM's grain flux.

    φ: the running mean where the flow is thicker than 2 grains, its median elsewhere, capped below phi_max
    (the model needs φ <= φ_zm); h = ⟨a⟩/φ with a = φh the grain content (grain_content); ū = ⟨a ū⟩/⟨a⟩ (a
    thin, noisy front weighs little)."""
    j = station_index(tw, x_m)
    ts = tw.timeseries()
    t = ts["t_s"]
    a, u, phi = grain_content(ts, j)
    h = np.nan_to_num(ts[f"h{j}_m"], nan=0.0)
    a_s = running_mean(t, a, window)
    q = running_mean(t, a * u, window)
    us = np.where(a_s > 1e-9, q / np.where(a_s > 1e-9, a_s, 1.0), 0.0)
    us = np.maximum(us, 0.0)
    thick = (h > 2e-3) & np.isfinite(phi) & (np.nan_to_num(phi) > 0)
    med = float(np.median(phi[thick])) if thick.any() else 0.55
    ph = running_mean(t, np.where(thick, phi, med), window)
    if phi_max is not None:
        ph = np.minimum(ph, 0.999 * phi_max)
    return t, a_s / ph, us, ph


# =========================================================================================== dead zone
# =========================================================================================== steady
STEADY_VARIANTS = {
    "model": {},
    "beta_5_4": {"beta": 1.25},
    "beta_1": {"beta_one": True},
    "FTd_0": {"ablate_FTd": True},
    "delta_h_1": {"delta_h_one": True},
    "eq13_printed": {"eq13": "printed"},
    "FTd_momentum": {"FTd_sign": "momentum"},
}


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


def measured_closures(run, base):
    """A closure set holding this run's own measured geometry (α_sl, α_zm of :func:`dead_zone_geometry`)."""
    p = run.path / "deadzone_steady.csv"
    if not p.exists():
        return None
    d = read_csv(p)
    gm = dead_zone_geometry(d["x_rel_wall_m"], d["dead_zone_top_m"], d["free_surface_m"], run.H)
    a_sl, a_zm = gm["alpha_sl_deg"], gm["alpha_zm_deg"]
    if not (math.isfinite(a_sl) and math.isfinite(a_zm) and a_sl > 0):
        return None
    tmin = run.theta - a_zm
    if not 0 <= tmin < run.theta:
        return None
    import dataclasses

    return dataclasses.replace(base, a=0.0, b_deg=float(a_sl), theta_min_deg=tmin, name=base.name + "+measured")


def steady_crosscheck(runs, closures, beta, rho_p=RHO_P):
    """One row per steady wall run: DEM FN (mean over the steady window, block se) and the model variants."""
    rows = []
    base = closures
    for r in of_kind(runs, "steady_wall"):
        closures, note = in_range(base, r.theta)
        st = r.station(0)
        h, u, phi = st.get("h_m"), st.get("u_m_s"), st.get("phi")
        if not all(v is not None and math.isfinite(v) for v in (h, u, phi)) or h <= 0:
            continue
        fn = steady_series(r, "FN_N_m")
        row = {"run": r.name, "chute": r.chute, "theta_deg": r.theta, "seed": r.seed, "H_m": r.H, "h_m": h,
               "u_m_s": u, "phi": phi,
               "Fr": u / math.sqrt(G * h * math.cos(math.radians(r.theta))),
               "FN_dem": float(r.results["FN_mean_N_m"]), "FN_dem_se": block_se(fn),
               "steady": bool(st.get("steady", True)), "closure_note": note}
        row["flowing"] = bool(row["Fr"] > 0.05)  # else the layer arrested: no overflow, outside the model
        for j in (1, 2):  # the stations nearer the wall (the long chutes: 125 d and 50 d upstream): the backwater
            sj = r.station(j)
            row[f"h_st{j}_m"] = sj.get("h_m", math.nan) if sj else math.nan
            row[f"x_st{j}_up_m"] = (r.results["wall_x_m"] - sj["x_m"]) if sj else math.nan
        phi_c = min(phi, 0.999 * closures.phi_zm)
        for name, kw in STEADY_VARIANTS.items():
            opts = dict(beta=beta)
            opts.update(kw)
            try:
                s = ob.steady_force(h=h, u=max(u, 0.0), phi=phi_c, theta_deg=r.theta, H=r.H, rho_p=rho_p,
                                    closures=closures, **opts)
                row[f"FN_{name}"] = s.FN
                if name == "model":
                    row.update({f"part_{k}": v for k, v in s.parts.items()})
                    row["L_model_m"] = s.L
            except ValueError:
                row[f"FN_{name}"] = math.nan
        # closure (iv) mu_zm = tan(theta_min) replaced by the run's measured bed friction under the dead zone
        row["FN_mu_measured"] = math.nan
        mu_m = measured_mu_zm(r)
        if mu_m is not None and math.isfinite(mu_m) and closures.theta_min_deg > 0:
            import dataclasses

            c = mu_m / math.tan(math.radians(closures.theta_min_deg))
            clm = dataclasses.replace(closures, c_mu=(c,), c_mu_theta_deg=(0.0,))
            try:
                row["FN_mu_measured"] = ob.steady_force(h=h, u=max(u, 0.0), phi=phi_c, theta_deg=r.theta, H=r.H,
                                                        rho_p=rho_p, closures=clm, beta=beta, mu_fit=True).FN
            except ValueError:
                pass
        mc = measured_closures(r, closures)
        row["FN_measured_geometry"] = math.nan
        if mc is not None:
            try:
                row["FN_measured_geometry"] = ob.steady_force(h=h, u=max(u, 0.0), phi=phi_c, theta_deg=r.theta,
                                                              H=r.H, rho_p=rho_p, closures=mc, beta=beta).FN
            except ValueError:
                pass
        # the model fed with the flow where its control volume begins: the measured free surface at x = -L
        # (L of the closures) as the S1 depth, the station's flux q = h u carried there (mass conservation)
        row["FN_S1_inflow"] = row["h_S1_m"] = math.nan
        dzp = r.path / "deadzone_steady.csv"
        if dzp.exists() and math.isfinite(row.get("L_model_m", math.nan)):
            dz = read_csv(dzp)
            x, fs = dz["x_rel_wall_m"], dz["free_surface_m"]
            Lm = row["L_model_m"]
            if -Lm >= x.min():
                h1 = float(np.interp(-Lm, x, fs))
                row["h_S1_m"] = h1
                try:
                    row["FN_S1_inflow"] = ob.steady_force(h=h1, u=max(u, 0.0) * h / h1, phi=phi_c, theta_deg=r.theta,
                                                          H=r.H, rho_p=rho_p, closures=closures, beta=beta).FN
                except ValueError:
                    pass
        # the paper's protocol (3.2): the incoming flow measured without the obstacle (the no-wall twin)
        row["FN_twin_inflow"] = math.nan
        tw = twin_of(runs, r)
        if tw is not None:
            s2 = tw.station(0)
            if all(s2.get(k) is not None and math.isfinite(s2.get(k)) for k in ("h_m", "u_m_s", "phi")):
                row.update(h_twin_m=s2["h_m"], u_twin_m_s=s2["u_m_s"])
                try:
                    row["FN_twin_inflow"] = ob.steady_force(h=s2["h_m"], u=max(s2["u_m_s"], 0.0),
                                                            phi=min(s2["phi"], 0.999 * closures.phi_zm),
                                                            theta_deg=r.theta, H=r.H, rho_p=rho_p, closures=closures,
                                                            beta=beta).FN
                except ValueError:
                    pass
        row["rel_err"] = row["FN_model"] / row["FN_dem"] - 1.0
        rows.append(row)
    return rows


def primary_steady(rows):
    """(scored, diagnostic) steady cross-check rows: the long chutes and the short ones if any long chute
    ran, else (all, [])."""
    long_ = [r for r in rows if r.get("chute") == "long"]
    if not long_:
        return list(rows), []
    return long_, [r for r in rows if r.get("chute") != "long"]


def per_slope(rows, keys, err_key=None):
    """Mean over seeds per slope; for each key its mean and the standard error (seed scatter, or the
    mean of the per-run se in err_key when only one seed or when that is larger)."""
    out = []
    for th in sorted({r["theta_deg"] for r in rows}):
        g = [r for r in rows if r["theta_deg"] == th]
        o = {"theta_deg": th, "n_seeds": len(g)}
        for k in keys:
            v = np.array([r[k] for r in g], float)
            ok = np.isfinite(v)
            o[k] = float(np.mean(v[ok])) if ok.any() else math.nan
            se = float(np.std(v[ok], ddof=1) / math.sqrt(ok.sum())) if ok.sum() > 1 else math.nan
            if err_key is not None and k == err_key[0]:
                within = float(np.nanmean([r[err_key[1]] for r in g])) / math.sqrt(len(g))
                se = within if not math.isfinite(se) else max(se, within)
            o[k + "_se"] = se
        out.append(o)
    return out


# =========================================================================================== transient
#: the free-surface angle used where the linear closure α_sl0 = aθ + b gives <= 0 (outside its range)
ALPHA_SL_FLOOR_DEG = 1.0


def in_range(closures, theta_deg):
    """(closures, note). A set with its own floor (closures.alpha_sl0_min_deg, written by the calibration)
    is used as it is, the note saying what the set flags at θ (floor applied, outside the calibrated range).
    A set without: itself where α_sl0(θ) = aθ + b > 0; else a copy whose b puts α_sl0(θ) at
    ALPHA_SL_FLOOR_DEG (the linear fit extrapolated below its data crosses zero), with a note saying so."""
    if getattr(closures, "alpha_sl0_min_deg", None) is not None:
        return closures, "; ".join(closures.notes(theta_deg))
    a_sl = closures.a * theta_deg + closures.b_deg
    if a_sl > 0:
        return closures, ""
    import dataclasses

    b = ALPHA_SL_FLOOR_DEG - closures.a * theta_deg
    note = (f"alpha_sl0 = a*theta + b = {a_sl:.2f} deg <= 0 at {theta_deg:g} deg (the fit extrapolated below its "
            f"data): evaluated with alpha_sl0 = {ALPHA_SL_FLOOR_DEG:g} deg")
    return dataclasses.replace(closures, b_deg=b), note


def transient_one(wr, tw, closures, beta, rho_p=RHO_P, c_mu=None):
    """Model FN(t) of the avalanche onto the wall (run wr), fed with the no-wall twin's flow at the wall."""
    closures, _ = in_range(closures, wr.theta)
    window = _window(wr)
    t, h, u, phi = incoming_flow(tw, wr.results["wall_x_m"], window, closures.phi_zm)
    kw = dict(theta_deg=wr.theta, H=wr.H, rho_p=rho_p, closures=closures, beta=beta)
    if c_mu is not None:
        import dataclasses

        cl = dataclasses.replace(closures, c_mu=(float(c_mu),), c_mu_theta_deg=(0.0,))
        kw.update(closures=cl, mu_fit=True)
    res = ob.transient_force(t, h, u, phi, **kw)
    ts = wr.timeseries()
    fn_model = np.interp(ts["t_s"], t, res.FN)
    return ts["t_s"], ts["FN_avg_N_m"], fn_model, res, (t, h, u, phi)


def _window(run):
    """The running-mean window of the run's FN_avg (from its case file; 0.05 s if unknown)."""
    try:
        import tomllib

        with open(run.case_file(), "rb") as f:
            return float(tomllib.load(f).get("measure", {}).get("average_window_s", 0.05))
    except (OSError, ValueError):
        return 0.05


def peak_metrics(t, fn_dem, fn_model, t_impact):
    i = int(np.nanargmax(fn_dem))
    k = int(np.nanargmax(fn_model))
    t_end = float(t[-1])
    tp = float(t[i])
    tail0 = tp + 0.5 * (t_end - tp)
    tail = t >= tail0
    m = {"FN_peak_dem": float(fn_dem[i]), "t_peak_dem": tp, "FN_peak_model": float(fn_model[k]),
         "t_peak_model": float(t[k]), "t_impact": float(t_impact),
         "tail_t0": tail0, "FN_tail_dem": float(np.nanmean(fn_dem[tail])),
         "FN_tail_model": float(np.nanmean(fn_model[tail]))}
    m["peak_rel_err"] = m["FN_peak_model"] / m["FN_peak_dem"] - 1.0
    m["t_peak_rel_err"] = m["t_peak_model"] / m["t_peak_dem"] - 1.0
    dti = m["t_peak_dem"] - t_impact
    m["t_peak_since_impact_rel_err"] = (m["t_peak_model"] - t_impact) / dti - 1.0 if dti > 0 else math.nan
    m["tail_rel_err"] = m["FN_tail_model"] / m["FN_tail_dem"] - 1.0 if m["FN_tail_dem"] else math.nan
    # how sharp the DEM's peak is: the span of times where its running mean is within 10 % of the maximum
    # (a broad plateau makes the peak's time ill-defined; reported beside the peak-time error)
    near = np.nonzero(np.asarray(fn_dem) >= 0.9 * m["FN_peak_dem"])[0]
    m["t90_first_dem"] = float(t[near[0]])
    m["t90_last_dem"] = float(t[near[-1]])
    return m


def fit_c_mu(wr, tw, closures, beta, rho_p=RHO_P, bounds=(0.0, 20.0)):
    """c_µ minimising the squared misfit of FN(t) after the DEM peak (paper 4.2.2: the tail); (c, rms)."""
    from scipy.optimize import minimize_scalar

    t, fn_dem, _, _, _ = transient_one(wr, tw, closures, beta, rho_p)
    after = t >= t[int(np.nanargmax(fn_dem))]

    def cost(c):
        fm = transient_one(wr, tw, closures, beta, rho_p, c_mu=c)[2]
        return float(np.nanmean((fm[after] - fn_dem[after]) ** 2))

    sol = minimize_scalar(cost, bounds=bounds, method="bounded", options={"xatol": 1e-4})
    return float(sol.x), math.sqrt(sol.fun)


def transient_crosscheck(runs, closures, beta, rho_p=RHO_P, c_mu_table=None):
    """One row per avalanche wall run: peak, its time, tail; the unfitted model and (if c_mu_table, a dict
    θ -> c_µ) the fitted-friction one."""
    rows, curves = [], []
    for wr in of_kind(runs, "avalanche_wall"):
        tw = twin_of(runs, wr)
        if tw is None:
            continue
        t, fd, fm, res, inc = transient_one(wr, tw, closures, beta, rho_p)
        row = {"run": wr.name, "theta_deg": wr.theta, "seed": wr.seed, "H_m": wr.H,
               "closure_note": in_range(closures, wr.theta)[1]}
        row.update(peak_metrics(t, fd, fm, res.t_impact))
        cur = {"run": wr.name, "theta_deg": wr.theta, "seed": wr.seed, "t": t, "FN_dem": fd, "FN_model": fm,
               "incoming": inc, "H": wr.H}
        if c_mu_table and wr.theta in c_mu_table:
            _, _, fmf, _, _ = transient_one(wr, tw, closures, beta, rho_p, c_mu=c_mu_table[wr.theta])
            mf = peak_metrics(t, fd, fmf, res.t_impact)
            row.update({f"fit_{k}": v for k, v in mf.items() if "model" in k or "rel_err" in k})
            row["c_mu"] = c_mu_table[wr.theta]
            cur["FN_model_fit"] = fmf
        rows.append(row)
        curves.append(cur)
    return rows, curves


# =========================================================================================== Savage–Hutter
def dem_geometry(run):
    """Reservoir and chute of an avalanche run, from its case file (cases/dem/<case>.toml)."""
    from dem.case import load_case

    p = run.case_file()
    if not p.exists():
        raise UserError("the case file of this run is missing (needed for the reservoir geometry)", source=str(p))
    case = load_case(p)
    params = run.summary.get("params", {})
    d = float(params.get("d_mean_m", 1e-3))
    pd = float(params.get("polydispersity", 0.1))
    r = case["reservoir"]
    # the builder's lattice fill (dem.build.reservoir_chute): n_cols × n_rows grains
    R = r["length_d"] * d
    n_cols = max(int((R - 0.2 * d) / (1.15 * d * (1 + pd))), 1)
    n_rows = int(r["fill_d"] * d / (1.15 * d * (1 + pd)))
    area = n_cols * n_rows * math.pi / 4 * d * d * (1 + pd * pd / 3)  # E[d^2] of the uniform law
    return {"d": d, "R_m": R, "aperture_m": r["aperture_d"] * d, "chute_m": r["chute_length_d"] * d,
            "grain_area_m2": area, "n_grains": n_cols * n_rows, "duration_s": case["case"]["duration_s"],
            "sample_dt_s": case["measure"]["sample_dt_s"], "stations_m": [s["x_m"] for s in run.results["stations"]]}


def sh_flow(tw, rheology, dx_d=2.0, order=2):
    """Savage–Hutter run of the DEM avalanche (no wall) with a Pouliquen law; probes at the DEM stations.

    The reservoir holds the DEM's grains at the flowing layer's packing: depth = grain area / (φ_2D of the
    flow at the first station, median over its body) / R; gate aperture H_r as in the DEM (1D gate model
    of savage_hutter.releases.reservoir)."""
    import savage_hutter as sh

    g = dem_geometry(tw)
    ts = tw.timeseries()
    a0 = grain_content(ts, 0)[0]
    body = a0 > 0.5 * np.max(running_mean(ts["t_s"], a0, 0.05))
    phi2d = 1.5 * float(np.nanmedian(ts["phi0"][body])) if body.any() else 0.8
    V = g["grain_area_m2"] / phi2d
    n = max(int(round(g["chute_m"] / (dx_d * g["d"]))), 10)
    grid = sh.Grid(0.0, g["chute_m"], n)
    rel = sh.releases.reservoir(grid, length=g["R_m"], depth=V / g["R_m"], aperture=g["aperture_m"],
                                theta_deg=tw.theta, k=1.0)
    law = sh.Pouliquen(rheology["delta1_deg"], rheology["delta2_deg"], rheology["beta"], rheology["L_m"])
    probes = [min(max(x, grid.x[0]), grid.x[-1]) for x in g["stations_m"]]
    run = sh.simulate(grid, rel.h0, rel.u0, theta_deg=tw.theta, law=law, t_end=g["duration_s"], order=order,
                      cfl=0.9, k=1.0, left=rel.left, right="outflow", probes=probes, probe_dt=g["sample_dt_s"])
    out = {}
    for x, xp in zip(g["stations_m"], probes):
        out[x] = run.probe(xp)
    return out, {"V_m2": V, "phi2d": phi2d, "n_cells": n, "dx_m": grid.dx, "reservoir_depth_m": V / g["R_m"]}


def body_errors(t, h_dem, u_dem, t_sh, h_sh, u_sh, window=0.05):
    """Relative errors of SH against DEM over the body of the avalanche (DEM h > h_max/2 at the station):
    of the body means of h and ū (the targets), and the rms of the time-resolved relative deviations."""
    hd = running_mean(t, np.nan_to_num(h_dem), window)
    qd = running_mean(t, np.nan_to_num(h_dem) * np.nan_to_num(u_dem), window)
    ud = np.where(hd > 1e-6, qd / np.where(hd > 1e-6, hd, 1), 0.0)
    hs = np.interp(t, t_sh, h_sh)
    us = np.interp(t, t_sh, u_sh)
    body = hd > 0.5 * hd.max()
    e = {"h_body_dem": float(hd[body].mean()), "h_body_sh": float(hs[body].mean()),
         "u_body_dem": float(ud[body].mean()), "u_body_sh": float(us[body].mean()),
         "t_body_start": float(t[body][0]), "t_body_end": float(t[body][-1]),
         "h_max_dem": float(hd.max()), "h_max_sh": float(np.max(h_sh))}
    e["h_rel_err"] = e["h_body_sh"] / e["h_body_dem"] - 1.0
    e["u_rel_err"] = e["u_body_sh"] / e["u_body_dem"] - 1.0
    e["h_rms_rel"] = float(np.sqrt(np.mean((hs[body] / hd[body] - 1) ** 2)))
    e["u_rms_rel"] = float(np.sqrt(np.mean((us[body] / np.where(ud[body] > 0, ud[body], np.nan) - 1) ** 2)))
    ta_d = float(t[np.argmax(hd > 0.05 * hd.max())])
    ta_s = float(t_sh[np.argmax(h_sh > 0.05 * hd.max())]) if np.any(h_sh > 0.05 * hd.max()) else math.nan
    e.update(t_arrival_dem=ta_d, t_arrival_sh=ta_s)
    return e, (t, hd, ud, hs, us)


def sh_crosscheck(runs, rheology, closures, beta, rho_p=RHO_P):
    """SH vs DEM at the wall station (every avalanche without a wall) and the chain SH → model vs DEM FN."""
    rows, curves = [], []
    for tw in of_kind(runs, "avalanche"):
        flow, info = sh_flow(tw, rheology)
        ts = tw.timeseries()
        wr = next((r for r in of_kind(runs, "avalanche_wall") if r.theta == tw.theta and r.seed == tw.seed), None)
        x_wall = wr.results["wall_x_m"] if wr is not None else max(flow)
        j = station_index(tw, x_wall)
        x = tw.results["stations"][j]["x_m"]
        t_sh, h_sh, u_sh = flow[x]
        # the DEM's grains at the packing SH holds them at (sh_flow: the body's median φ): like for like
        a_j, u_j, phi_j = grain_content(ts, j)
        h_j = a_j / (info["phi2d"] / 1.5)
        e, cur = body_errors(ts["t_s"], h_j, u_j, t_sh, h_sh, u_sh, _window(tw))
        row = {"run": tw.name, "theta_deg": tw.theta, "seed": tw.seed, "x_m": x}
        row.update(e)
        row.update({f"sh_{k}": v for k, v in info.items()})
        c = {"run": tw.name, "theta_deg": tw.theta, "seed": tw.seed, "x_m": x, "t": cur[0], "h_dem": cur[1],
             "u_dem": cur[2], "t_sh": t_sh, "h_sh": h_sh, "u_sh": u_sh}
        if wr is not None:
            # the chain: SH incoming flow at the wall -> model, against the DEM wall force
            phi_med = info["phi2d"] / 1.5  # the packing of SH's volume
            phi = min(phi_med, 0.999 * closures.phi_zm)
            res = ob.transient_force(t_sh, h_sh, np.maximum(u_sh, 0), np.full_like(t_sh, phi), theta_deg=tw.theta,
                                     H=wr.H, rho_p=rho_p, closures=in_range(closures, tw.theta)[0], beta=beta)
            tws = wr.timeseries()
            fm = np.interp(tws["t_s"], t_sh, res.FN)
            m = peak_metrics(tws["t_s"], tws["FN_avg_N_m"], fm, res.t_impact)
            row.update({f"chain_{k}": v for k, v in m.items()})
            c.update(t_wall=tws["t_s"], FN_dem=tws["FN_avg_N_m"], FN_chain=fm)
        rows.append(row)
        curves.append(c)
    return rows, curves


# =========================================================================================== tables
def write_csv(path, rows, keys=None):
    path = Path(path)
    if keys is None:
        keys = []
        for r in rows:
            keys += [k for k in r if k not in keys and not isinstance(r[k], (list, dict, np.ndarray))]
    with open(path, "w") as f:
        f.write(",".join(keys) + "\n")
        for r in rows:
            f.write(",".join(_fmt(r.get(k, math.nan)) for k in keys) + "\n")


def _fmt(v):
    if isinstance(v, str):
        return v.replace(",", ";")
    if isinstance(v, (bool, np.bool_)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return "nan" if not math.isfinite(v) else f"{float(v):.6g}"
    return str(v)


def summary_table(steady_rows, transient_rows, sh_rows):
    """The model-vs-DEM table (one row per check and slope, seeds averaged): quantity, DEM, model,
    relative error, target, met."""
    out = []
    # the long chutes (inflow 250 d upstream, outside the backwater) are the test of the steady model; the
    # 200 d chutes (the wall's backwater fills the period, so no station sees the undisturbed inflow) are
    # reported as diagnostics, without a target
    for chute in ("long", "short"):
        rows_c = [r for r in steady_rows if r.get("chute", "short") == chute]
        scored = chute == "long" or not any(r.get("chute") == "long" for r in steady_rows)
        tag = "" if scored else " (200 d chute: inflow inside the backwater)"
        for g in per_slope(rows_c, ["FN_dem", "FN_model", "FN_S1_inflow", "FN_twin_inflow", "flowing"],
                           ("FN_dem", "FN_dem_se")):
            flows = g["flowing"] == 1.0
            checks = [("steady FN" + tag if flows else "steady FN (arrested: no overflow)" + tag, "FN_model",
                       scored and flows)]
            if flows:
                checks.append(("steady FN with the inflow at S1 (diagnostic)" + tag, "FN_S1_inflow", False))
                if chute == "short":
                    checks.append(("steady FN with the no-wall twin inflow" + tag, "FN_twin_inflow", False))
            for q, k, with_target in checks:
                err = g[k] / g["FN_dem"] - 1
                if not math.isfinite(err) and k != "FN_model":
                    continue
                tg = TARGETS["steady_FN"] if with_target else math.nan
                out.append({"check": q, "theta_deg": g["theta_deg"], "n_seeds": g["n_seeds"], "dem": g["FN_dem"],
                            "dem_se": g["FN_dem_se"], "model": g[k], "rel_err": err, "target": tg,
                            "met": bool(abs(err) <= tg) if with_target else ""})
    if transient_rows:
        for g in per_slope(transient_rows, ["FN_peak_dem", "FN_peak_model", "t_peak_dem", "t_peak_model",
                                            "FN_tail_dem", "FN_tail_model"]):
            for q, a, b, tg in (("transient peak FN", "FN_peak_dem", "FN_peak_model", "peak_FN"),
                                ("transient peak time", "t_peak_dem", "t_peak_model", "peak_time"),
                                ("transient tail FN", "FN_tail_dem", "FN_tail_model", None)):
                err = g[b] / g[a] - 1
                out.append({"check": q, "theta_deg": g["theta_deg"], "n_seeds": g["n_seeds"], "dem": g[a],
                            "dem_se": g[a + "_se"], "model": g[b], "rel_err": err,
                            "target": TARGETS[tg] if tg else math.nan,
                            "met": (abs(err) <= TARGETS[tg]) if tg else ""})
    if sh_rows:
        for g in per_slope(sh_rows, ["h_body_dem", "h_body_sh", "u_body_dem", "u_body_sh"]):
            for q, a, b, tg in (("SH h at the wall station", "h_body_dem", "h_body_sh", "sh_h"),
                                ("SH u at the wall station", "u_body_dem", "u_body_sh", "sh_u")):
                err = g[b] / g[a] - 1
                out.append({"check": q, "theta_deg": g["theta_deg"], "n_seeds": g["n_seeds"], "dem": g[a],
                            "dem_se": g[a + "_se"], "model": g[b], "rel_err": err, "target": TARGETS[tg],
                            "met": abs(err) <= TARGETS[tg]})
        chain = [r for r in sh_rows if "chain_FN_peak_dem" in r]
        if chain:
            for g in per_slope(chain, ["chain_FN_peak_dem", "chain_FN_peak_model", "chain_t_peak_dem",
                                       "chain_t_peak_model"]):
                for q, a, b, tg in (("chain peak FN", "chain_FN_peak_dem", "chain_FN_peak_model", "peak_FN"),
                                    ("chain peak time", "chain_t_peak_dem", "chain_t_peak_model", "peak_time")):
                    err = g[b] / g[a] - 1
                    out.append({"check": q, "theta_deg": g["theta_deg"], "n_seeds": g["n_seeds"], "dem": g[a],
                                "dem_se": g[a + "_se"], "model": g[b], "rel_err": err, "target": TARGETS[tg],
                                "met": abs(err) <= TARGETS[tg]})
    return out


TABLE_KEYS = ("check", "theta_deg", "n_seeds", "dem", "dem_se", "model", "rel_err", "target", "met")


# =========================================================================================== figures
def all_figures(cal, steady_rows, transient_rows, transient_curves, sh_rows, sh_curves, out_dir):
    """docs/figures/validation_*.png: closures, Pouliquen, steady FN/H (Fig. 5 analogue), transient FN(t)
    (Fig. 6 analogue), Savage–Hutter stations and the chain."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cl = cal.closures
    written = []
    geo = cal.data["steady_geometry"]
    # --- closures (Fig. 4 analogue) --------------------------------------------------------------
    fig, ax = plt.subplots(2, 2, figsize=(10, 7.5))
    th = np.array([g["theta_deg"] for g in geo])
    tt = np.linspace(th.min() - 2, th.max() + 2, 50)
    ax[0, 0].plot(th, [g["alpha_sl_deg"] for g in geo], "ko", label="DEM (per run)")
    ax[0, 0].plot(tt, cl.a * tt + cl.b_deg, "k-", label=f"fit a θ + b: a = {cl.a:.3g}, b = {cl.b_deg:.3g}°")
    ax[0, 0].set(xlabel="θ (°)", ylabel="α_sl0 (°)", title="free-surface angle over the dead zone")
    ax[0, 0].legend(fontsize=8)
    al = np.linspace(0, 0.5 * math.pi, 50)
    ax[0, 1].plot([g["alpha_rad"] for g in geo], [g["delta_h"] for g in geo], "ko", label="DEM")
    ax[0, 1].plot(al, 1 / (1 - (1 - cl.e) / (0.5 * math.pi) * al), "k-", label=f"1/(1 − κα), e = {cl.e:g}")
    if "delta_h" in cal.fits:
        ef = cal.fits["delta_h"]["e"]
        ax[0, 1].plot(al, 1 / (1 - (1 - ef) / (0.5 * math.pi) * al), "k--", label=f"best e = {ef:.3g}")
    ax[0, 1].set(xlabel="α = (α_zm + α_sl)/2 (rad)", ylabel="δh = h_e/h", title="depth ratio")
    ax[0, 1].legend(fontsize=8)
    ax[1, 0].plot(th, [g["L_over_H"] for g in geo], "ko", label="DEM: foot of the top's line")
    ax[1, 0].plot(th, [g["L_eq_m"] / g["H_m"] for g in geo], "k^", mfc="none", label="DEM: area triangle L_eq")
    tt2 = tt[tt > cl.theta_min_deg + 0.5]
    ax[1, 0].plot(tt2, 1 / np.tan(np.radians(tt2 - cl.theta_min_deg)), "k-",
                  label=f"1/tan(θ − θ_min), θ_min = {cl.theta_min_deg:.3g}°")
    ax[1, 0].set(xlabel="θ (°)", ylabel="L/H", title="dead-zone length", yscale="log")
    ax[1, 0].legend(fontsize=8)
    ax[1, 1].plot(th, th - np.array([g["alpha_zm_deg"] for g in geo]), "ko", label="θ − α_zm (line fit of the top)")
    ax[1, 1].plot(th, th - np.array([g["alpha_zm_eq_deg"] for g in geo]), "k^", mfc="none",
                  label="θ − atan(H/L_eq) (area triangle)")
    ax[1, 1].axhline(cl.theta_min_deg, color="k", label="θ_min")
    ex = cal.data.get("deadzone_extra")
    if ex:
        ax[1, 1].plot([r["theta_deg"] for r in ex], np.degrees(np.arctan([r["mu_zm"] for r in ex])), "rs",
                      label="atan(µ̄_zm) measured")
    ax[1, 1].set(xlabel="θ (°)", ylabel="angle (°)", title="θ_min and the dead-zone friction")
    ax[1, 1].legend(fontsize=8)
    fig.tight_layout()
    p = out_dir / "validation_closures.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    written.append(p)
    # --- Pouliquen --------------------------------------------------------------------------------
    if cal.rheology is not None:
        from .fits import pouliquen_hstop, pouliquen_theta_stop

        r = cal.rheology
        fp = cal.data["flow_points"]
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        for p_ in fp:
            te = p_["theta_eff_deg"]
            if p_["flowing"] and r["delta1_deg"] < te < r["delta2_deg"]:
                x = p_["h_m"] / pouliquen_hstop(te, r["delta1_deg"], r["delta2_deg"], r["L_m"])
                ax[0].plot(x, p_["Fr"], "ko" if p_["steady"] else "k^", mfc="none" if p_["h_m"] < 8e-3 else None)
        xx = np.linspace(0, ax[0].get_xlim()[1] if fp else 10, 10)
        ax[0].plot(xx, r["beta"] * xx, "k-", label=f"Fr = β h/h_stop, β = {r['beta']:.3g}")
        ax[0].set(xlabel="h/h_stop(θ_eff)", ylabel="Fr", title="flows without a wall (▲: not steady, at θ_eff)")
        ax[0].legend(fontsize=8)
        tt = np.linspace(r["delta1_deg"] + 0.3, r["delta2_deg"] - 0.1, 100)
        ax[1].plot(tt, pouliquen_hstop(tt, r["delta1_deg"], r["delta2_deg"], r["L_m"]) * 1e3, "k-",
                   label="h_stop(θ) fitted")
        hs = cal.data.get("hstop")
        if hs:
            ax[1].plot([q["theta_stop_deg"] for q in hs], [q["h_m"] * 1e3 for q in hs], "rs", label="arrest (ramps)")
        ax[1].plot([q["theta_eff_deg"] for q in fp if q["flowing"]], [q["h_m"] * 1e3 for q in fp if q["flowing"]], "ko",
                   mfc="none", label="flows (at θ_eff)")
        pr = cal.data.get("probes", [])
        if pr:
            ax[1].plot([q["theta_deg"] for q in pr if q["stopped"]], [q["h_m"] * 1e3 for q in pr if q["stopped"]], "bx",
                       label="probe stopped")
            ax[1].plot([q["theta_deg"] for q in pr if not q["stopped"]],
                       [q["h_m"] * 1e3 for q in pr if not q["stopped"]], "b+", label="probe flows")
        ax[1].set(xlabel="θ (°)", ylabel="h (mm)", ylim=(0, 30), title="h_stop(θ)")
        ax[1].legend(fontsize=8)
        fig.tight_layout()
        p = out_dir / "validation_pouliquen.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)
    # --- steady FN/H (Fig. 5 analogue) -------------------------------------------------------------
    if steady_rows:
        keys = ["FN_dem"] + [f"FN_{k}" for k in STEADY_VARIANTS] + ["FN_measured_geometry", "FN_S1_inflow", "FN_twin_inflow",
                                                                  "FN_mu_measured"]
        prim, other = primary_steady(steady_rows)
        g = per_slope(prim, keys, ("FN_dem", "FN_dem_se"))
        ths = [q["theta_deg"] for q in g]
        Hm = np.mean([q["H_m"] for q in prim])
        fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
        ax[0].errorbar(ths, [q["FN_dem"] / Hm / 1e3 for q in g], yerr=[2 * q["FN_dem_se"] / Hm / 1e3 for q in g],
                       fmt="ko", label="DEM (±2 se)" + (", 500 d chute" if other else ""))
        if other:
            go = per_slope(other, ["FN_dem", "FN_model"], ("FN_dem", "FN_dem_se"))
            ax[0].plot([q["theta_deg"] for q in go], [q["FN_dem"] / Hm / 1e3 for q in go], "s", color="0.6", mfc="none",
                       label="DEM, 200 d chute (diagnostic)")
            ax[1].plot([q["theta_deg"] for q in go], [100 * (q["FN_model"] / q["FN_dem"] - 1) for q in go], "s",
                       color="0.6", mfc="none", label="model, 200 d chute")
        sty = {"model": "k-", "beta_5_4": "b-.", "beta_1": "g-.", "FTd_0": "k--", "delta_h_1": "k:",
               "eq13_printed": "r-", "FTd_momentum": "m--", "measured_geometry": "c-", "mu_measured": "c--", "S1_inflow": "y-",
               "twin_inflow": "0.5"}
        for k, s_ in sty.items():
            ax[0].plot(ths, [q[f"FN_{k}"] / Hm / 1e3 for q in g], s_, label=k.replace("_", " "))
        ax[0].set(xlabel="θ (°)", ylabel="FN/H (kPa)", title=f"steady flows, H = h (β = {cal.beta:.3g})")
        ax[0].legend(fontsize=7)
        ax[1].axhspan(-10, 10, color="0.9")
        for k, s_ in sty.items():
            ax[1].plot(ths, [100 * (q[f"FN_{k}"] / q["FN_dem"] - 1) for q in g], s_, label=k.replace("_", " "))
        ax[1].set(xlabel="θ (°)", ylabel="model/DEM − 1 (%)", title="error (grey: target ±10 %)")
        fig.tight_layout()
        p = out_dir / "validation_steady.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)
    # --- transient (Fig. 6 analogue) and the chain ---------------------------------------------------
    if transient_curves:
        ths = sorted({c["theta_deg"] for c in transient_curves})
        fig, ax = plt.subplots(1, len(ths), figsize=(4.2 * len(ths), 3.8), squeeze=False)
        for i, t_ in enumerate(ths):
            a = ax[0, i]
            for c in [c for c in transient_curves if c["theta_deg"] == t_]:
                fmax = np.nanmax(c["FN_dem"])
                lab = c["seed"] == min(q["seed"] for q in transient_curves if q["theta_deg"] == t_)
                a.plot(c["t"], c["FN_dem"] / fmax, "k.", ms=2, label="DEM" if lab else None)
                a.plot(c["t"], c["FN_model"] / fmax, "b--", label="model" if lab else None)
                if "FN_model_fit" in c:
                    a.plot(c["t"], c["FN_model_fit"] / fmax, "b-", label="model, µ_fit = c_µ µ_zm" if lab else None)
            for c in [c for c in sh_curves if c["theta_deg"] == t_ and "FN_chain" in c]:
                fmax = np.nanmax(c["FN_dem"])
                lab = c["seed"] == min(q["seed"] for q in sh_curves if q["theta_deg"] == t_)
                a.plot(c["t_wall"], c["FN_chain"] / fmax, "r-", lw=1, label="chain SH → model" if lab else None)
            a.set(xlabel="t (s)", ylabel="FN / FN_max,DEM", title=f"avalanche θ = {t_:g}°")
            a.legend(fontsize=7)
        fig.tight_layout()
        p = out_dir / "validation_transient.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)
    if sh_curves:
        ths = sorted({c["theta_deg"] for c in sh_curves})
        fig, ax = plt.subplots(2, len(ths), figsize=(4.2 * len(ths), 6), squeeze=False)
        for i, t_ in enumerate(ths):
            for c in [c for c in sh_curves if c["theta_deg"] == t_]:
                lab = c["seed"] == min(q["seed"] for q in sh_curves if q["theta_deg"] == t_)
                ax[0, i].plot(c["t"], c["h_dem"] * 1e3, "k-", lw=1, label="DEM" if lab else None)
                ax[0, i].plot(c["t_sh"], c["h_sh"] * 1e3, "r--", label="Savage–Hutter" if lab else None)
                ax[1, i].plot(c["t"], c["u_dem"], "k-", lw=1)
                ax[1, i].plot(c["t_sh"], c["u_sh"], "r--")
            ax[0, i].set(ylabel="h (mm)", title=f"θ = {t_:g}°, x = {c['x_m'] * 1e3:.0f} mm")
            ax[1, i].set(xlabel="t (s)", ylabel="ū (m/s)")
            ax[0, i].legend(fontsize=7)
        fig.tight_layout()
        p = out_dir / "validation_sh.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)
    return written


# =========================================================================================== markdown
def _pct(v):
    return "—" if v is None or not math.isfinite(v) else f"{100 * v:+.1f} %"


def _g(v, d=4):
    return "—" if v is None or not math.isfinite(v) else f"{v:.{d}g}"


def markdown(cal, table, steady_rows, transient_rows, sh_rows):
    """The tables of docs/validation.md, from the calibration and the cross-check rows."""
    L = []
    F = cal.fits
    cl = cal.closures
    L.append("### Fitted closures (obstacle/data/%s.toml)\n" % cl.name)
    L.append("| parameter | value | se | data | residual |")
    L.append("|---|---|---|---|---|")

    def row(name, f, key, unit="", scale=1.0):
        if f is None:
            return
        L.append(f"| {name} | {_g(f[key] * scale)}{unit} | {_g(f.se[key] * scale, 2)} | n = {f.n} | rms {_g(f.rms * scale, 3)}"
                 f"{unit} |")

    row("a (α_sl0 = aθ + b)", F.get("alpha_sl0"), "a")
    row("b", F.get("alpha_sl0"), "b_deg", "°")
    row("θ_min (line fit of the dead zone's top)", F.get("theta_min"), "theta_min_deg", "°")
    row("θ_min (triangle of the dead zone's area; check)", F.get("theta_min_area"), "theta_min_deg", "°")
    row("µ̄_zm measured (closure: tan θ_min = %.3g)" % math.tan(math.radians(cl.theta_min_deg)), F.get("mu_zm"), "mu_zm")
    row("φ_zm" + (" (interior of the final states)" if "phi_zm_grid" in F else ""), F.get("phi_zm"), "phi_zm")
    row("φ_zm, grid mean over the dead cells (biased low by the edge cells; check)", F.get("phi_zm_grid"), "phi_zm")
    row("e best fit of δh = 1/(1 − κα) (closure uses %g)" % cl.e, F.get("delta_h"), "e")
    row("β (velocity profiles)", F.get("beta"), "beta")
    row("τ_zm (√(H/g))", F.get("tau_zm"), "tau_zm")
    row("τ_sl (√(H/g))", F.get("tau_sl"), "tau_sl")
    if "delta_h" in F:
        L.append(f"\nδh against the closure 1/(1 − κα) with e = {cl.e:g}: rms {F['delta_h'].extra['rms_closure']:.3g} "
                 f"({100 * F['delta_h'].extra['rel_rms_closure']:.1f} %).")
    if "slope" in F.get("theta_min", type("x", (), {"extra": {}})()).extra:
        ft = F["theta_min"]
        L.append(f"Constancy of θ − α_zm in θ: slope {ft.extra['slope']:.3g} ± {ft.extra['slope_se']:.2g} (closure: 0).")
    L.append("c_µ(θ) (tail fits): " + ", ".join(f"{t:g}°: {c:.3g}" for t, c in zip(cl.c_mu_theta_deg, cl.c_mu)))
    if cal.rheology is not None:
        fp = F["pouliquen"]
        r = cal.rheology
        L.append(f"\n### Pouliquen law of the DEM grains (wallforce/data/rheology.toml [{cl.name}])\n")
        L.append("| δ1 | δ2 | β | L | n flows | n arrests | rms Fr |")
        L.append("|---|---|---|---|---|---|---|")
        se = fp.se
        L.append(f"| {r['delta1_deg']:.3g} ± {se.get('delta1_deg', 0):.2g}° | {r['delta2_deg']:.3g} ± "
                 f"{se.get('delta2_deg', 0):.2g}° | {r['beta']:.3g}" + (" (fixed)" if "beta" in fp.extra["fixed"] else
                                                                      f" ± {se.get('beta', 0):.2g}")
                 + f" | {r['L_m'] * 1e3:.3g} ± {se.get('L', 0) * 1e3:.2g} mm | {fp.extra['n_flow']} | {fp.extra['n_stop']}"
                 f" | {fp.extra['rms_Fr']:.3g} ({100 * fp.extra['rel_rms_Fr']:.1f} %) |")
        if "pouliquen_steady_only" in F:
            fs_ = F["pouliquen_steady_only"]
            g = fs_.values
            if fs_.extra.get("at_bound"):
                L.append(f"\nSteady flows only ({fs_.extra['n_flow']} flows): not identifiable — "
                         f"{', '.join(fs_.extra['at_bound'])} at a bound of the fit; the unsteady flows (at θ_eff) are "
                         "what constrain δ2.")
            else:
                L.append(f"\nSteady flows only: δ1 = {g['delta1_deg']:.3g}°, δ2 = {g['delta2_deg']:.3g}°, "
                         f"β = {g['beta']:.3g}, L = {g['L'] * 1e3:.3g} mm.")
        L.append("\n| run | θ (°) | θ_eff (°) | h (mm) | ū (m/s) | Fr | steady |")
        L.append("|---|---|---|---|---|---|---|")
        for p in cal.data["flow_points"]:
            L.append(f"| {p['run']} | {p['theta_deg']:g} | {p['theta_eff_deg']:.2f} | {p['h_m'] * 1e3:.2f} | "
                     f"{p['u_m_s']:.3f} | {p['Fr']:.3f} | {'yes' if p['steady'] else 'no'} |")
    pr = [p for p in cal.data.get("probes", []) if "agrees" in p]
    if pr:
        ok = sum(p["agrees"] for p in pr)
        L.append(f"\nh_stop probes (a layer released at θ for 1 s, stopped or not; not fitted): the fitted h_stop(θ) "
                 f"predicts {ok} of {len(pr)} right.\n")
        L.append("| run | θ (°) | h (mm) | DEM | h_stop(θ) predicts |")
        L.append("|---|---|---|---|---|")
        for p in pr:
            L.append(f"| {p['run']} | {p['theta_deg']:g} | {p['h_m'] * 1e3:.2f} | {'stopped' if p['stopped'] else 'flows'} | "
                     f"{'stopped' if p['predicted_stopped'] else 'flows'}{'' if p['agrees'] else ' (**wrong**)'} |")
    prim, other = primary_steady(steady_rows)
    for rows_c, title in ((prim, "500 d chutes, inflow 250 d upstream of the wall" if other else ""),
                          (other, "200 d chutes (diagnostic: the inflow station is inside the backwater)")):
        if not rows_c:
            continue
        L.append("\n### Steady FN (Fig. 5 analogue): model against the DEM time average, per slope (seeds averaged)"
                 + (f" — {title}" if title else "") + "\n")
        keys = ["FN_dem"] + [f"FN_{k}" for k in STEADY_VARIANTS] + ["FN_measured_geometry", "FN_S1_inflow", "FN_twin_inflow",
                                                                  "FN_mu_measured"]
        g = per_slope(rows_c, keys, ("FN_dem", "FN_dem_se"))
        L.append("| θ | seeds | DEM FN (N/m) | model | err | β = 5/4 | β = 1 | FT_d = 0 | δh = 1 | eq 13 printed | "
                 "FT_d momentum | measured geometry | µ̄_zm measured | inflow at S1 | no-wall twin inflow |")
        L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for q in g:
            d = q["FN_dem"]
            L.append(f"| {q['theta_deg']:g}° | {q['n_seeds']} | {d:.3g} ± {q['FN_dem_se']:.2g} | {q['FN_model']:.3g} | "
                     f"{_pct(q['FN_model'] / d - 1)} | " + " | ".join(_pct(q[f'FN_{k}'] / d - 1) for k in
                                                                  ("beta_5_4", "beta_1", "FTd_0", "delta_h_1",
                                                                   "eq13_printed", "FTd_momentum",
                                                                   "measured_geometry", "mu_measured", "S1_inflow", "twin_inflow")) + " |")
        if rows_c is prim and other:
            L.append("\nThe inflow of the 500 d chutes: depth at the stations 250 d (the model's input), 125 d and 50 d "
                     "upstream of the wall (the backwater), per run.\n")
            L.append("| run | θ | h (250 d) mm | h (125 d) | h (50 d) | ū (250 d) m/s | Fr | ū steady over the window |")
            L.append("|---|---|---|---|---|---|---|---|")
            for r in sorted(rows_c, key=lambda r: (r["theta_deg"], r["seed"])):
                L.append(f"| {r['run']} | {r['theta_deg']:g}° | {1e3 * r['h_m']:.2f} | {1e3 * r['h_st1_m']:.2f} | "
                         f"{1e3 * r['h_st2_m']:.2f} | {r['u_m_s']:.3f} | {r['Fr']:.2f} | {'yes' if r['steady'] else 'no'} |")
    if transient_rows:
        L.append("\n### Avalanches (Fig. 6 analogue): transient model fed with the DEM's incoming flow\n")
        L.append("| run | H (mm) | DEM peak (N/m) | model | err | DEM t_peak (s) | DEM ≥ 90 % of peak (s) | model | err | "
                 "err since impact | DEM tail | model tail | err | c_µ | fitted tail err |")
        L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for r in transient_rows:
            L.append(f"| {r['run']} | {r['H_m'] * 1e3:.2f} | {r['FN_peak_dem']:.3g} | {r['FN_peak_model']:.3g} | "
                     f"{_pct(r['peak_rel_err'])} | {r['t_peak_dem']:.3f} | {r['t90_first_dem']:.2f}–{r['t90_last_dem']:.2f} | "
                     f"{r['t_peak_model']:.3f} | "
                     f"{_pct(r['t_peak_rel_err'])} | {_pct(r['t_peak_since_impact_rel_err'])} | {r['FN_tail_dem']:.3g} | "
                     f"{r['FN_tail_model']:.3g} | {_pct(r['tail_rel_err'])} | {_g(r.get('c_mu', math.nan), 3)} | "
                     f"{_pct(r.get('fit_tail_rel_err', math.nan))} |")
    if sh_rows:
        L.append("\n### Savage–Hutter (calibrated Pouliquen law) against the DEM at the wall station, and the chain\n")
        L.append("| run | body (s) | DEM h (mm) | SH h | err | DEM ū (m/s) | SH ū | err | rms h, ū | arrival DEM/SH (s) | "
                 "chain peak err | chain t_peak err |")
        L.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for r in sh_rows:
            L.append(f"| {r['run']} | {r['t_body_start']:.2f}–{r['t_body_end']:.2f} | {r['h_body_dem'] * 1e3:.2f} | "
                     f"{r['h_body_sh'] * 1e3:.2f} | {_pct(r['h_rel_err'])} | {r['u_body_dem']:.3f} | {r['u_body_sh']:.3f} | "
                     f"{_pct(r['u_rel_err'])} | {100 * r['h_rms_rel']:.0f} %, {100 * r['u_rms_rel']:.0f} % | "
                     f"{r['t_arrival_dem']:.3f} / {r['t_arrival_sh']:.3f} | {_pct(r.get('chain_peak_rel_err', math.nan))} | "
                     f"{_pct(r.get('chain_t_peak_rel_err', math.nan))} |")
    L.append("\n### Targets (issue 6), seeds averaged\n")
    L.append("| check | θ | DEM | model | error | target | met |")
    L.append("|---|---|---|---|---|---|---|")
    for r in table:
        tg = "—" if not math.isfinite(r["target"]) else f"±{100 * r['target']:.0f} %"
        met = "" if r["met"] == "" else ("yes" if r["met"] else "**no**")
        L.append(f"| {r['check']} | {r['theta_deg']:g}° | {_g(r['dem'])} | {_g(r['model'])} | {_pct(r['rel_err'])} | {tg} | "
                 f"{met} |")
    if cal.notes:
        L.append("\nNotes of the calibration:\n")
        L.extend(f"- {n}" for n in cal.notes)
    return "\n".join(L) + "\n"
