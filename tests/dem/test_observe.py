"""Observers on synthetic states with known answers: φ convention, h, ū, β, the dead zone, running means."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from dem.observe import DeadZoneGrid, Station, dead_zone_geometry, running_mean

D = 1e-3


def _state(x, y, r, vx, vy=None):
    n = len(x)
    return SimpleNamespace(x=np.asarray(x, float), y=np.asarray(y, float), r=np.full(n, r) if np.isscalar(r) else r,
                           vx=np.asarray(vx, float), vy=np.zeros(n) if vy is None else np.asarray(vy, float),
                           kind=np.zeros(n, np.int64))


def _hex(nx, ny, a=D):
    """Hexagonal packing of touching discs of diameter a, rows from y = a/2."""
    xs, ys = [], []
    for j in range(ny):
        for i in range(nx):
            xs.append((i + 0.5 * (j % 2)) * a)
            ys.append(0.5 * a + j * a * math.sqrt(3) / 2)
    return np.array(xs), np.array(ys)


def test_hexagonal_packing_fraction_and_depth():
    x, y = _hex(60, 20)
    s = _state(x, y, 0.5 * D, np.ones(x.size))
    st = Station(30 * D, 20 * D, 0.0, 0.5 * D, 30 * D)
    r = st.sample(s)
    phi2d = math.pi / (2 * math.sqrt(3))  # 0.9069
    # the core strips of a hexagonal packing: observed 0.9068
    assert r["phi2d"] == pytest.approx(phi2d, rel=5e-3)
    assert r["phi"] == pytest.approx(2 / 3 * r["phi2d"])  # the 3D-equivalent convention (REFERENCE §4)
    h_true = 20 * D * math.sqrt(3) / 2 + (1 - math.sqrt(3) / 2) * D  # top of the last row
    assert r["h_m"] == pytest.approx(h_true, rel=0.03)  # observed 0.4 %
    assert r["u_m_s"] == pytest.approx(1.0)
    assert r["beta"] == pytest.approx(1.0)


def test_bagnold_profile_gives_beta_5_4():
    x, y = _hex(60, 40)
    h = y.max() + 0.5 * D
    u = 1.0 * (h ** 1.5 - (h - y) ** 1.5)
    st = Station(30 * D, 40 * D, 0.0, 0.25 * D, 50 * D)
    st.sample(_state(x, y, 0.5 * D, u))
    # β = 5/4 for the Bagnold profile; observed 1.246 (the discrete rows; the strip sampling)
    assert st.reduce()["beta"] == pytest.approx(1.25, abs=0.02)


def test_dead_zone_triangle():
    # grains at rest in a triangle of height H = 10 d and length L = 30 d against a wall at x = 0, moving above
    H, L = 10 * D, 30 * D
    x, y = _hex(120, 16)
    x = x - 100 * D
    surf = H * (1 + x / L)
    still = (x > -L) & (y < surf)
    vx = np.where(still, 0.0, 0.3)
    s = _state(x, y, 0.5 * D, vx)
    g = DeadZoneGrid(0.0, 60 * D, 0.0, 20 * D, 2 * D, D, threshold_m_s=0.01)
    for _ in range(3):
        g.sample(s)
    m, top, fs, xc = g.measure()
    # observed L = 30 d (the grid's 2 d columns), α_zm = 17.6° for atan(H/L) = 18.4°
    assert m["L_m"] == pytest.approx(L, abs=2.5 * D)
    assert math.degrees(m["alpha_zm_rad"]) == pytest.approx(math.degrees(math.atan(H / L)), abs=3.0)
    # flat free surface over the zone: observed 2.2° (the column-wise body fraction of a hexagonal packing)
    assert abs(math.degrees(m["alpha_sl_rad"])) < 3.0


def test_dead_zone_on_a_slow_basal_layer():
    # the triangle of test_dead_zone_triangle on a basal layer of 2 rows at rest everywhere (the grains touching
    # the base of a slow flow): the flood fill runs along that layer to the end of the grid; the geometry above
    # the layer (dead_zone_geometry) recovers the triangle
    H, L = 10 * D, 30 * D
    x, y = _hex(120, 16)
    x = x - 100 * D
    surf = H * (1 + x / L)
    still = ((x > -L) & (y < surf)) | (y < 2 * D)
    s = _state(x, y, 0.5 * D, np.where(still, 0.0, 0.3))
    g = DeadZoneGrid(0.0, 60 * D, 0.0, 20 * D, 2 * D, D, threshold_m_s=0.01)
    g.sample(s)
    m, top, fs, xc = g.measure()
    assert m["L_m"] == pytest.approx(60 * D)  # the flood fill: the whole grid
    geo = dead_zone_geometry(xc, top, fs, H)
    assert geo["b_m"] == pytest.approx(2 * D)  # the basal layer: the 2 lowest 1 d rows
    # the part of the triangle above b is (H - b)/H of it, 24 d long: where its top line meets b (L_line) and the
    # triangle of its area (L_eq); observed L_line = 23.6 d, L_eq = 23.5 d (the grid's 2 d columns, 1 d cells)
    # (tolerances: twice the observed errors, 0.4-0.5 d and 0.2 deg)
    L_above = L * (H - 2 * D) / H
    assert geo["L_line_m"] == pytest.approx(L_above, abs=1.0 * D)
    assert geo["L_eq_m"] == pytest.approx(L_above, abs=1.0 * D)
    assert geo["alpha_zm_deg"] == pytest.approx(math.degrees(math.atan(H / L)), abs=0.5)


def test_dead_zone_geometry_ignores_the_basal_layer():
    x = np.arange(-0.099, 0.0, 0.002)
    H, b, L = 0.01, 0.001, 0.04
    sl = (H - b) / L
    top = b + np.maximum(0.0, H - b + sl * x)  # triangle of length L on a basal layer b, up to H at the wall
    fs = 0.015 + math.tan(math.radians(5.0)) * x
    g = dead_zone_geometry(x, top, fs, H)
    assert g["b_m"] == pytest.approx(b)
    assert g["alpha_zm_deg"] == pytest.approx(math.degrees(math.atan(sl)), rel=1e-6)
    assert g["L_line_m"] == pytest.approx(L, rel=1e-6)
    assert g["L_eq_m"] == pytest.approx(L, rel=0.06)  # the columns' sampling of the triangle
    assert g["alpha_sl_deg"] == pytest.approx(5.0, rel=1e-6)


def test_running_mean():
    t = np.linspace(0, 1, 101)
    f = np.sin(2 * np.pi * 5 * t) + 2.0
    a = running_mean(t, f, 0.2)
    # a window of one period averages the oscillation out (observed max |a - 2| = 0.03 inside: 21 samples
    # for a 20-sample period)
    assert np.all(np.abs(a[15:-15] - 2.0) < 0.06)


def test_basal_friction_under_the_dead_zone():
    from dem.observe import basal_friction

    x = (np.arange(0, 100) + 0.5) * D
    s = SimpleNamespace(x=x, kind=np.ones(x.size, np.int64), group=np.zeros(x.size, np.int64))
    ff = np.zeros((x.size, 2))
    ff[:, 1] = -1.0                      # the grains press on the base
    ff[:, 0] = 0.3
    ff[60:, 0] = 0.25
    # wall at 100 d, dead zone L = 30 d: only the base grains in [70 d, 100 d) count
    assert basal_friction(s, ff, 100 * D, 30 * D) == pytest.approx(0.25)
    # periodic: a wall at 10 d with L = 20 d takes the grains in [90 d, 100 d) and [0, 10 d)
    assert basal_friction(s, ff, 10 * D, 20 * D, Lx=100 * D) == pytest.approx((10 * 0.25 + 10 * 0.3) / 20)
