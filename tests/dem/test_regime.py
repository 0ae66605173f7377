"""The regime measurements (dem/regime.py) on hand-built configurations whose answers are known: grain content,
depth from content, mass held upstream, crest crossings (the overflow discharge), the wall-pressure profile and
k, the contact forces on a segment wall (against the kernel), the reflected bore; and the case wiring."""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

import dem
from dem.case import load_case, parse_case, run_case, CaseError
from dem.regime import (PHI_DENSE_MIN, block_se, bore, content, crest_crossings, depth_from_content, held_mass,
                        pressure_profile, segment_wall_normal_forces)
from dem.system import FROZEN, MOBILE, REMOVED, System

D = 1e-3
G = 9.81


def test_content_counts_the_grains_in_the_window_exactly_and_wraps():
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 100 * D, 500)
    r = rng.uniform(0.45 * D, 0.55 * D, 500)
    inside = (x >= 40 * D) & (x < 60 * D)
    a = content(x, r, 50 * D, 20 * D)
    assert a == pytest.approx(2 / 3 * np.sum(np.pi * r[inside] ** 2) / (20 * D), rel=1e-12)
    # periodic: a window across x = 0 sees the grains at both ends
    Lx = 100 * D
    wrap = (x < 10 * D) | (x >= 90 * D)
    assert content(x, r, 0.0, 20 * D, Lx) == pytest.approx(2 / 3 * np.sum(np.pi * r[wrap] ** 2) / (20 * D),
                                                           rel=1e-12)


def test_depth_from_content_is_not_inflated_by_a_dilute_cloud():
    # a dense station: h = a/phi; a few grains (phi ~ 1e-4) get the depth of their grains packed at phi_in
    a = np.array([5e-3, 1e-5])
    h = depth_from_content(a, np.array([0.5, 1e-4]), phi_ref=0.45)
    assert h[0] == pytest.approx(1e-2)
    assert h[1] == pytest.approx(1e-5 / 0.45)
    assert depth_from_content(2e-3, PHI_DENSE_MIN - 1e-9, 0.5) == pytest.approx(4e-3)


def test_held_mass_counts_mobile_grains_upstream_of_the_wall():
    x = np.array([0.5, 0.95, 0.99, 1.0, 1.01, 0.05]) * 0.1
    m = np.array([1.0, 2.0, 4.0, 8.0, 16.0, 32.0]) * 1e-6
    kind = np.array([MOBILE, MOBILE, FROZEN, MOBILE, MOBILE, MOBILE])
    # wall at x = 0.1 m: within 10 mm upstream are the grains at 0.095 (mobile) and 0.099 (frozen: not counted)
    M10, M60 = held_mass(x, m, kind, 0.1, [0.01, 0.06], D)
    assert M10 == pytest.approx(2e-6 / D)
    assert M60 == pytest.approx((1e-6 + 2e-6) / D)
    # periodic over 0.1 m, wall at 0.002: 10 mm upstream wraps to [0.092, 0.1) ∪ [0, 0.002), which holds
    # 0.095 (2), 0.1 ≡ 0 (8) and 0.101 ≡ 0.001 (16)
    Mw = held_mass(x, m, kind, 0.002, [0.01], D, Lx=0.1)[0]
    assert Mw == pytest.approx((2e-6 + 8e-6 + 16e-6) / D)


def test_crest_crossings_give_the_discharge_of_a_uniform_stream():
    # a periodic stream of grains at speed u through x_w: the net count over a time T is the flux × T
    Lx, u, n, dt = 0.1, 0.3, 400, 0.002
    rng = np.random.default_rng(1)
    x = rng.uniform(0, Lx, n)
    alive = np.ones(n, bool)
    total = 0
    for _ in range(50):
        xn = (x + u * dt) % Lx
        total += crest_crossings(x, xn, alive, 0.05, Lx).sum()
        x = xn
    # exactly the grains that started within u T upstream of x_w have crossed it
    x0 = np.random.default_rng(1).uniform(0, Lx, n)
    assert total == np.count_nonzero((x0 >= 0.05 - u * 50 * dt) & (x0 < 0.05))
    # backwards crossings count −1; a teleported (re-injected) grain and a dead grain are not crossings
    xp = np.array([0.049, 0.051, 0.099, 0.049])
    xq = np.array([0.051, 0.049, 0.001, 0.055])
    c = crest_crossings(xp, xq, np.array([True, True, True, False]), 0.05, 0.0, max_step=0.02)
    assert c.tolist() == [1, -1, 0, 0]
    c = crest_crossings(np.array([0.0, 0.09]), np.array([0.095, 0.02]), np.ones(2, bool), 0.05, 0.0, max_step=0.02)
    assert c.tolist() == [0, 0]


def test_pressure_profile_recovers_k_of_a_hydrostatic_wall():
    # σ_xx = k ρ_p φ g cosθ (h − z) on a wall of height H < h, in bins of d: k(z) = k and k_wall = k exactly,
    # Σ σ dz = the force per width
    k, rho, phi, th, h, H = 0.7, 2450.0, 0.5, 25.0, 12 * D, 8 * D
    edges = np.linspace(0, H, 9)
    zc = 0.5 * (edges[1:] + edges[:-1])
    fx = k * rho * phi * G * math.cos(math.radians(th)) * (h - zc) * D * np.diff(edges)  # force per bin (N)
    pr, kw = pressure_profile(edges, zc, fx, D, H, h, phi, rho, G, th)
    assert np.allclose(pr["k"], k, rtol=1e-12)
    assert kw == pytest.approx(k, rel=1e-12)
    assert np.sum(pr["sigma_xx_Pa"] * np.diff(edges)) == pytest.approx(fx.sum() / D, rel=1e-12)
    # above the free surface (h_w < H) only the wetted face counts
    _, kw2 = pressure_profile(edges, zc, fx, D, H, 4 * D, phi, rho, G, th)
    assert math.isfinite(kw2)


def test_segment_wall_forces_match_the_kernel():
    # a settled pile against a segment wall (a frictional rough base, 20°): the instantaneous normal forces of
    # the contacts on the wall, from the state, equal the kernel's force on the segment over the next step
    rng = np.random.default_rng(2)
    p = dem.DEFAULT
    x, y, d, vx, vy, _ = dem.build.lattice_fill(rng, 80, 0.0, 10 * D, 0.0, p, periodic=True)
    s = System(x, y, d, vx=vx, vy=vy, params=p, theta_deg=20.0)
    s.add_segment("base", -1 * D, 0, 11 * D, 0)
    s.add_segment("wall", 10 * D, 0, 10 * D, 30 * D)
    s.add_segment("back", -1 * D, 30 * D, -1 * D, 0)
    dem.build.settle(s, max_time_s=0.1, ke_per_grain_J=1e-12)
    iw = s.segment_index("wall")
    fx, yc = segment_wall_normal_forces(s.x, s.y, s.vx, s.vy, s.r, s.m, s.kind, s.seg[iw], p.k_n_N_m, p.c_e)
    f, _ = s.step(1)
    assert fx.size >= 5
    # the vertical face: the tangential force is along y, so the x force is the normal force (observed 1e-16)
    assert fx.sum() == pytest.approx(f[iw, 0], rel=1e-9)
    assert np.all((yc >= 0) & (yc <= 30 * D))


def _front(t, D_, c, tw, h0, h1, u0, phi):
    A = np.zeros((t.size, D_.size))
    U = np.full_like(A, np.nan)
    for j, dj in enumerate(D_):
        tf = 0.1 + (D_.max() - dj) / 1.0  # the incoming front arrives from upstream at 1 m/s
        tb = tw + dj / c
        A[:, j] = np.where(t >= tb, phi * h1, np.where(t >= tf, phi * h0, 0.0))
        U[:, j] = np.where(t >= tb, 0.0, np.where(t >= tf, u0, np.nan))
    return A, U


def test_bore_speed_and_depths_of_a_sharp_reflected_front():
    t = np.arange(0, 2, 0.002)
    Dv = np.array([5, 20, 50, 100, 150, 200]) * D
    A, U = _front(t, Dv, 0.15, 0.3, 5 * D, 15 * D, 0.5, 0.5)
    rows, c, se = bore(t, Dv, A, U, 0.5)
    # observed: c exact to 3e-5 relative (the arrival times are shifted alike by the smoothing), depths exact
    assert c == pytest.approx(0.15, rel=1e-3)
    for r in rows[1:]:
        assert r["h1_m"] == pytest.approx(5 * D, rel=1e-9)
        assert r["h2_m"] == pytest.approx(15 * D, rel=1e-9)
        assert r["u1_m_s"] == pytest.approx(0.5, rel=1e-9)
        assert r["u2_m_s"] == pytest.approx(0.0, abs=1e-12)
        assert r["t_bore_s"] == pytest.approx(0.3 + r["D_m"] / 0.15, abs=0.02)


def test_a_thinning_tail_that_slows_down_is_no_bore():
    t = np.arange(0, 2, 0.002)
    Dv = np.array([5, 50, 100]) * D
    A = np.tile(np.where(t > 0.2, 0.5 * 6 * D * np.exp(-(t - 0.2)), 0.0)[:, None], (1, 3))
    U = np.tile(np.where(t > 0.2, 0.8 * np.exp(-3 * (t - 0.2)), np.nan)[:, None], (1, 3))
    rows, c, _ = bore(t, Dv, A, U, 0.5)
    assert all(math.isnan(r["t_bore_s"]) for r in rows)
    assert math.isnan(c)


def test_block_se_of_white_noise():
    y = np.random.default_rng(0).normal(0, 1, 8000)
    # the standard error of the mean of 8000 independent samples is 1/sqrt(8000) = 0.0112; 8 blocks: ±25 %
    assert block_se(y) == pytest.approx(1 / math.sqrt(8000), rel=0.5)
    assert math.isnan(block_se([1.0, 2.0]))


def _tiny_regime(tmp_path, **measure):
    case = load_case("cases/dem/tiny.toml")
    case["case"]["duration_s"] = 0.04
    case["measure"].update(backwater_D_d=[2.0, 6.0, 12.0, 20.0], backwater_width_d=4.0, held_mass_D_d=[5.0, 10.0],
                           pressure_window_s=0.01, **measure)
    case["output"]["snapshot"] = False
    return run_case(case, tmp_path, progress=False)


def test_case_regime_outputs_and_identities(tmp_path):
    s = _tiny_regime(tmp_path)
    reg = s["results"]["regime"]
    # a wall of frozen grains: its pressure profile is the exact mean force per wall grain, so Σ σ dz = FN
    assert reg["wall_pressure"]["sum_sigma_dz_N_m"] == pytest.approx(reg["FN_N_m"], rel=1e-9)
    assert reg["FN_N_m"] == pytest.approx(s["results"]["FN_mean_N_m"], rel=1e-12)
    assert len(reg["stations"]) == 4 and reg["inflow"]["D_m"] == pytest.approx(20 * D)
    for f in ("backwater.csv", "backwater_t.csv", "wall_pressure_t.csv"):
        assert (tmp_path / f).exists()
    json.loads((tmp_path / "summary.json").read_text())  # strict JSON
    # the held mass within 10 d: at most all the mobile mass, and it is read from the grains
    M = reg["held_mass"]["10"]["M_kg_m"]
    assert 0 < M < s["n_mobile"] * dem.DEFAULT.mass(1.1 * D) / D


def test_regime_measurements_do_not_change_the_trajectory(tmp_path):
    a = tmp_path / "a"
    b = tmp_path / "b"
    a.mkdir()
    b.mkdir()
    s1 = _tiny_regime(a)
    case = load_case("cases/dem/tiny.toml")
    case["case"]["duration_s"] = 0.04
    case["output"]["snapshot"] = False
    s2 = run_case(case, b, progress=False)
    assert (a / "timeseries.csv").read_text() == (b / "timeseries.csv").read_text()
    assert s1["results"]["FN_mean_N_m"] == s2["results"]["FN_mean_N_m"]


def test_case_rejects_bad_regime_keys():
    base = {"case": {"name": "x", "theta_deg": 20.0, "duration_s": 0.1}}
    with pytest.raises(CaseError) as e:
        parse_case({**base, "measure": {"backwater_D_d": []}})
    assert e.value.field == "[measure] backwater_D_d"
    with pytest.raises(CaseError) as e:
        parse_case({**base, "measure": {"held_mass_D_d": [10, -5]}})
    assert e.value.field == "[measure] held_mass_D_d"
    with pytest.raises(CaseError):
        parse_case({**base, "measure": {"pressure_window_s": 0.0}})


def test_arrest_front_of_a_sharp_bore_and_of_a_tail_that_only_slows():
    from dem.regime import arrest_front

    t = np.arange(0, 2, 0.002)
    Dv = np.array([5, 20, 50, 100, 150, 200]) * D
    A, U = _front(t, Dv, 0.15, 0.3, 5 * D, 15 * D, 0.5, 0.5)
    rows, c, _ = arrest_front(t, Dv, A, U, 0.5, D, G)
    # the material behind the synthetic bore is at rest: the arrest front is the bore (observed c to 3e-5)
    assert c == pytest.approx(0.15, rel=1e-3)
    assert rows[2]["h2_m"] == pytest.approx(15 * D, rel=1e-9)
    # a flow that slows to half its speed but keeps moving (u > 0.1 sqrt(g d)) has no arrest front
    U2 = np.where(np.isfinite(U), np.where(U == 0.0, 0.2, U), np.nan)
    rows, c, _ = arrest_front(t, Dv, A, U2, 0.5, D, G)
    assert all(math.isnan(r["t_bore_s"]) for r in rows) and math.isnan(c)
