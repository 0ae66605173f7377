"""Reservoir modes: the gate opens at t = 0 (avalanche, finite mass leaving the domain) and the recirculating
mode (grains leaving downstream re-enter the reservoir)."""

import json

import numpy as np

from dem.case import parse_case, run_case


def _case(mode, tmp_path, **wall):
    data = {"case": {"name": mode, "mode": mode, "theta_deg": 30.0, "duration_s": 0.3},
            "reservoir": {"length_d": 10.0, "fill_d": 12.0, "aperture_d": 6.0, "chute_length_d": 25.0,
                          "settle_s": 0.03},
            "wall": wall,
            "measure": {"stations_x_d": [10.0], "dead_zone_length_d": 10.0, "dead_zone_window_s": 0.02},
            "output": {"snapshot": False, "save_state": True}}
    out = tmp_path / mode
    out.mkdir()
    return run_case(parse_case(data), out, progress=False), out


def test_avalanche_gate_releases_a_finite_mass(tmp_path):
    s, out = _case("avalanche", tmp_path)
    st = np.load(out / "state_final.npz")
    mob = st["kind"] == 0
    # grains left the reservoir through the aperture, some already left the chute's end (removed)
    assert s["n_grains"] < s["n_total_created"] and np.any(st["x"][mob] > 0)
    ts = (out / "timeseries.csv").read_text().splitlines()
    assert len(ts) > 10


def test_recirculating_keeps_the_mass(tmp_path):
    s, out = _case("recirculating", tmp_path, height_d=3.0, x_d=15.0)
    st = np.load(out / "state_final.npz")
    mob = st["kind"] == 0
    # none removed: every grain created is still there (and some went round: see the FN on the wall)
    assert mob.sum() + np.sum(st["kind"] == 1) == s["n_total_created"]
    assert np.all(st["x"][mob] < 25e-3 + 1e-3)
    summ = json.loads((out / "summary.json").read_text())
    assert summ["n_reinjected"] > 5  # observed 7 at 0.25 s, 14 at 0.4 s
    assert summ["results"]["FN_mean_N_m"] is not None


def test_snapshot_of_an_emptied_domain(tmp_path):
    # an avalanche at a steep slope can leave the domain entirely before the end of the run
    from dem.build import periodic_chute
    from dem.plot import snapshot

    s = periodic_chute(1, 50, 30, 20.0)
    s.remove(s.kind == 0)
    snapshot(s, tmp_path / "empty.png")
    assert (tmp_path / "empty.png").stat().st_size > 0


def test_reinjection_lands_on_the_settled_pile_not_on_falling_grains():
    # the recirculating mode re-injects leaving grains 1.5 d above the reservoir's fill level; grains injected a
    # moment ago and still in the air must not lift the next ones (the highest-grain rule stacked each batch
    # 1.5 d above the last: the 900 d run failed at t = 1.92 s, grains dropped from ever higher)
    from dem.build import reservoir_chute
    from dem.case import _reinject
    from dem.system import MOBILE

    s = reservoir_chute(1, 30.0, 25.0, 20.0, 12.0, gate_aperture_d=6.0)
    d0 = s.params.d_mean_m
    y_bed = float(np.max(s.y[s.kind != MOBILE]))
    mob = np.nonzero(s.kind == MOBILE)[0]
    top = float(np.max(s.y[mob] + s.r[mob]))  # the (unsettled, looser than PHI_2D_FILL) lattice's top
    rng = np.random.default_rng(0)
    for k in range(40):  # 40 batches of one grain each, no time step in between (all still airborne)
        _reinject(s, mob[k:k + 1], rng, y_bed)
    y_new = s.y[mob[:40]]
    # 40 grains over 13 columns and 5 d windows: each window gains ≤ ~12 grains, ≤ 2 d of level; the old rule
    # put the 40th grain 60 d above the pile
    assert y_new.max() < top + (1.5 + 2.0) * d0, (y_new.max() - top) / d0
    assert y_new.min() > y_bed + 5 * d0  # on the pile, not in it
