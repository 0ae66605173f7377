"""The chain against the DEM in the paper's own systems (issue 12 item 1): ``wallforce calibrate --checks paper``.

The runs of cases/reference/dem/regimes/ made from cases/dem/paper_*.toml (seed §3.2):

* ``paper_steady_<θ>_wall`` — a flow fed from the reservoir (aperture H_r = 35 d), recirculating, onto a wall
  H = 10 d at x0 = 900 d. The steady flow solver with the wall, fed at the run's first station (450 d) with the
  DEM's inflow there, as :func:`.sh_wall.steady_one` does on the 500 d chutes: backwater depths at the other
  stations, FN_flow, the control-volume model at its inlet and fed with the undisturbed inflow.
* ``paper_avalanche_<θ>_wall`` with its no-wall twin ``paper_avalanche_<θ>`` (same seed) — the reservoir's mass
  onto a wall H = h_max at x0 = 500 d: the whole chain release → flow with the wall → force
  (:func:`.sh_wall.avalanche_one`, the lab avalanches' Pouliquen set and release) against the DEM's FN(t).

Targets as issue 11's (:data:`.sh_wall.TARGETS`). These runs are kept out of the calibration's fit set
(cases/reference/dem/README.md); here they are a held-out check of the chain at the paper's scale.
"""

from __future__ import annotations

import obstacle as ob

from .checks import Check, CheckResult, register
from .runs import RHO_P
from .sh_wall import TARGETS, _p, avalanche_rows, steady_one, summarize


def _case(run):
    return str(run.summary.get("case", ""))


def paper_check(runs, ctx):
    cl = ctx.closures if ctx.closures is not None else ob.closures()
    beta = 1.25 if ctx.beta is None else ctx.beta
    rho_p = ctx.rho_p or RHO_P
    rows = []
    for r in runs:
        if _case(r).startswith("paper_steady_") and r.wall:
            rows.append({"kind": "steady", **steady_one(r, ctx.rheology, cl, beta, rho_p)})
    by_name = {(_case(r), r.seed): r for r in runs}
    walls = [wr for wr in runs if _case(wr).startswith("paper_avalanche_") and _case(wr).endswith("_wall")]
    a_rows, curves = avalanche_rows([(wr, by_name.get((_case(wr)[:-len("_wall")], wr.seed))) for wr in walls],
                                    ctx.rheology, cl, beta, rho_p)
    rows += a_rows
    return CheckResult(rows=rows, curves=curves, summary=summarize(rows))


def markdown(res):
    lines = ["### The chain in the paper's systems (issue 12: 900 d reservoir-fed steady flows, avalanches at 500 d)", ""]
    st = [r for r in res.rows if r["kind"] == "steady"]
    if st:
        lines += [f"Steady, wall H = 10 d at 900 d, the solver fed at 450 d with the DEM inflow (signed errors; "
                  f"targets: backwater {100 * TARGETS['backwater']:.0f} %, FN {100 * TARGETS['steady_FN']:.0f} %):", "",
                  "| run | θ (°) | Fr in | H/h in | h 200 d | h 50 d | FN DEM (N/m) | FN_flow | FN model at inlet | "
                  "FN model undisturbed |", "|---|---|---|---|---|---|---|---|---|---|"]
        for r in st:
            lines.append(f"| {r['run']} | {r['theta_deg']:g} | {r['Fr_in']:.2f} | {r['H_m'] / r['h_in_m']:.2f} | "
                         f"{_p(r.get('h_err_200d'))} | {_p(r.get('h_err_50d'))} | {r['FN_dem']:.2f} | "
                         f"{_p(r.get('FN_flow_err'))} | {_p(r.get('FN_cv_inlet_err'))} | "
                         f"{_p(r.get('FN_cv_undisturbed_err'))} |")
        lines.append("")
    av = [r for r in res.rows if r["kind"] == "avalanche"]
    if av:
        lines += ["Avalanches onto a wall H = h_max at 500 d, the whole chain (set "
                  + ", ".join(sorted({r.get("rheology", "") for r in av})) + ", release "
                  + ", ".join(sorted({r.get("release", "") for r in av}))
                  + f"; targets: peak {100 * TARGETS['peak']:.0f} %, its time {100 * TARGETS['t_peak']:.0f} %, tail "
                  f"{100 * TARGETS['tail']:.0f} %):", "",
                  "| run | θ (°) | H (d) | FN peak DEM (N/m) | its time (s) | quantity | FN_flow | model at the inlet | "
                  "+ deposit |", "|---|---|---|---|---|---|---|---|---|"]
        for r in av:
            for q, k in (("peak", "peak_rel_err"), ("time of the peak", "t_peak_rel_err"), ("tail", "tail_rel_err")):
                lines.append(f"| {r['run']} | {r['theta_deg']:g} | {r['H_m'] / 1e-3:.2f} | {r['cv_FN_peak_dem']:.2f} | "
                             f"{r['cv_t_peak_dem']:.2f} | {q} | {_p(r.get('flow_' + k))} | {_p(r.get('cv_' + k))} | "
                             f"{_p(r.get('cv_deposit_' + k))} |")
        lines.append("")
    return lines


register(Check("paper", paper_check, markdown=markdown, runs_from="regimes",
               doc="the chain in the paper's own systems (900 d steady, avalanches at 500 d) against the DEM"))
