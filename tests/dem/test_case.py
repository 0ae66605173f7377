"""Case files and the `wallforce dem` command, end to end on the tiny case."""

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from dem.case import CaseError, load_case, parse_case, run_case
from dem.io import load_state, save_state
from wallforce import dem_command
from wallforce.errors import UserError

ROOT = Path(__file__).resolve().parents[2]


def _cli(argv):
    p = argparse.ArgumentParser(prog="wallforce")
    sub = p.add_subparsers()
    dem_command.register(sub)
    a = p.parse_args(argv)
    return a.func(a)


def test_unknown_keys_are_errors_naming_the_key():
    base = {"case": {"name": "x", "theta_deg": 20.0, "duration_s": 1.0}}
    with pytest.raises(CaseError) as e:
        parse_case({**base, "wal": {}})
    assert e.value.field == "[wal]"
    with pytest.raises(CaseError) as e:
        parse_case({"case": {**base["case"], "theta": 3}})
    assert e.value.field == "[case] theta"
    with pytest.raises(CaseError) as e:
        parse_case({"case": {**base["case"], "dt_ratio": 10}})
    assert e.value.field == "[case] dt_ratio"
    with pytest.raises(CaseError) as e:
        parse_case({"case": {"name": "x", "duration_s": 1.0}})
    assert e.value.field == "[case] theta_deg"


def test_all_shipped_cases_parse():
    files = sorted((ROOT / "cases" / "dem").glob("*.toml"))
    assert files
    for f in files:
        load_case(f)


def test_tiny_case_end_to_end(tmp_path):
    out = tmp_path / "tiny"
    assert _cli(["dem", str(ROOT / "cases/dem/tiny.toml"), "--out", str(out), "--no-progress"]) == 0
    s = json.loads((out / "summary.json").read_text())
    for k in ("n_grains", "n_steps", "dt_s", "contact_time_s", "particle_steps_per_s"):
        assert s[k] > 0, k
    assert s["dt_s"] == pytest.approx(s["contact_time_s"] / 20)
    for f in ("timeseries.csv", "profile0.csv", "snapshot.png", "state_final.npz", "deadzone_steady.csv",
              "deadzone_t.csv", "deadzone_profiles_t.csv"):
        assert (out / f).stat().st_size > 0
    # every dead-zone window keeps its profile (dead-zone top, free surface per column), so its geometry
    # above the basal layer can be re-measured afterwards; the window rows carry that geometry
    head = (out / "deadzone_t.csv").read_text().splitlines()
    for k in ("L_m", "L_eq_m", "L_line_m", "basal_layer_m", "alpha_zm_line_deg", "mu_zm_eq"):
        assert k in head[0].split(","), k
    prof = (out / "deadzone_profiles_t.csv").read_text().splitlines()
    assert prof[0] == "t_s,x_rel_wall_m,dead_zone_top_m,free_surface_m"
    assert len(prof) - 1 == 8 * (len(head) - 1)  # 16 d grid of 2 d columns per window
    for k in ("L_eq_m", "L_line_m", "basal_layer_m", "alpha_zm_line_deg", "alpha_sl_line_deg", "mu_zm_eq"):
        assert k in s["results"], k
    # the grains push the wall down the slope
    assert s["results"]["FN_mean_N_m"] > 0
    # refuses to overwrite; user errors are one-line UserErrors
    with pytest.raises(UserError, match="exists"):
        _cli(["dem", str(ROOT / "cases/dem/tiny.toml"), "--out", str(out), "--no-progress"])
    bad = tmp_path / "bad.toml"
    bad.write_text('[case]\nname = "b"\ntheta_deg = 20\nduration_s = 1\nbogus = 1\n')
    with pytest.raises(UserError, match=r"\[case\] bogus"):
        _cli(["dem", str(bad), "--out", str(tmp_path / "b")])
    assert not (tmp_path / "b").exists()


def test_state_roundtrip_and_restart(tmp_path):
    c = load_case(ROOT / "cases/dem/tiny.toml")
    from dem.case import build_system

    s = build_system(c)
    s.step(500)
    for ext in ("npz", "csv"):
        save_state(tmp_path / f"st.{ext}", s)
        st = load_state(tmp_path / f"st.{ext}")
        assert np.array_equal(st["x"], s.x) and np.array_equal(st["vx"], s.vx)
        assert np.array_equal(st["kind"], s.kind)
    # a case started from a given state rebuilds it exactly
    data = {"case": {"name": "r", "theta_deg": 24.0, "duration_s": 0.002},
            "grains": {"n_mobile": 300, "length_d": 40.0}, "wall": {"height_d": 4.0},
            "start": {"state": str(tmp_path / "st.csv")}, "output": {"snapshot": False, "save_state": False}}
    s2 = build_system(parse_case(data))
    assert np.array_equal(s2.x, s.x) and np.array_equal(s2.d, s.d) and np.array_equal(s2.group, s.group)
