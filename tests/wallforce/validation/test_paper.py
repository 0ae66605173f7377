"""The check in the paper's systems (wallforce.validation.paper, issue 12) reproduces its committed table: the
900 d steady run and the avalanche onto the wall at 500 d at 32° (seed 1) are rerun through the chain and compared
with cases/reference/dem/calib/crosscheck_paper.csv (written by `wallforce calibrate --checks paper`); the
numbers are a deterministic function of the committed DEM data."""
import csv
import json
import math
from pathlib import Path

import pytest

from wallforce.validation import paper, sh_wall
from wallforce.validation.calibrate import calibrate
from wallforce.validation.checks import CheckResult
from wallforce.validation.runs import load_runs

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT / "cases" / "reference" / "dem"
TABLE = DATA / "calib" / "crosscheck_paper.csv"


def _committed():
    with open(TABLE, newline="") as fh:
        return {(r["kind"], r["run"]): r for r in csv.DictReader(fh)}


@pytest.fixture(scope="module")
def cal():
    return calibrate(DATA, only=json.loads((DATA / "calib" / "calibration.json").read_text())["runs"])


@pytest.fixture(scope="module")
def runs():
    return {r.name: r for r in load_runs(DATA / "regimes")}


def _close(a, b):
    """The table keeps 6 significant digits (tables.write_csv)."""
    a, b = float(a), float(b)
    return (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-5, abs=1e-12)


def test_avalanche_row_is_reproduced(cal, runs):
    wr, tw = runs["paper_avalanche_32_wall_s1"], runs["paper_avalanche_32_s1"]
    rh, release = sh_wall.avalanche_rheology(cal.rheology)
    row, _ = sh_wall.avalanche_one(tw, wr, rh, cal.closures, cal.beta, release=release)
    want = _committed()[("avalanche", wr.name)]
    for k in ("flow_peak_rel_err", "cv_peak_rel_err", "cv_t_peak_rel_err", "cv_tail_rel_err", "impulse_cv"):
        assert _close(row[k], want[k]), k
    assert float(want["H_m"]) == pytest.approx(wr.H)


def test_steady_row_is_reproduced(cal, runs):
    run = runs["paper_steady_32_wall_s1"]
    row = sh_wall.steady_one(run, cal.rheology, cal.closures, cal.beta)
    want = _committed()[("steady", run.name)]
    for k in ("h_sh_200d_m", "h_sh_50d_m", "FN_flow", "FN_cv_inlet", "FN_cv_undisturbed"):
        assert _close(row[k], want[k]), k
    # fed 450 d upstream of the wall with the DEM's inflow there: the stations 200 d and 50 d upstream see the DEM's
    # flow (observed +2 %, +4 %; the supercritical flow is not backed up that far)
    assert abs(row["h_err_200d"]) < 0.15 and abs(row["h_err_50d"]) < 0.15


def test_the_check_picks_the_paper_runs_and_their_twins(cal, runs):
    sel = [runs[n] for n in ("paper_steady_32_wall_s1", "paper_avalanche_32_s1", "paper_avalanche_32_wall_s1",
                             "paper_avalanche_18_wall_s1")]  # the last without its twin: skipped
    extra = [r for r in runs.values() if r.name.startswith("regime_av32_H2x")]  # not a paper run: ignored
    from wallforce.validation.checks import CheckContext

    res = paper.paper_check(sel + extra, CheckContext.from_calibration(cal))
    assert isinstance(res, CheckResult)
    assert sorted((r["kind"], r["run"]) for r in res.rows) == [("avalanche", "paper_avalanche_32_wall_s1"),
                                                               ("steady", "paper_steady_32_wall_s1")]
    text = "\n".join(paper.markdown(res))
    assert "paper_steady_32_wall_s1" in text and "paper_avalanche_32_wall_s1" in text
