import numpy as np
import pytest

import obstacle as ob
from obstacle import plots

PNG = b"\x89PNG\r\n\x1a\n"
EX = dict(h=0.01, u=0.8, phi=0.58, H=0.01, rho_p=2450.0, closures="default")  # the provisional set, 16-32 deg


@pytest.fixture(scope="module")
def sweep():
    th = np.linspace(16.5, 32, 6)
    return {"model": [ob.steady_force(theta_deg=x, **EX) for x in th],
            "FT_d = 0": [ob.steady_force(theta_deg=x, ablate_FTd=True, **EX) for x in th]}


@pytest.fixture(scope="module")
def transient():
    t = np.linspace(0, 1, 401)
    h = 0.02 * np.clip(t - 0.1, 0, None) / 0.15 * np.exp(1 - np.clip(t - 0.1, 0, None) / 0.15)
    return ob.transient_force(t, h, 0.8, 0.58, theta_deg=22.0, H=0.02, rho_p=2450.0, closures="default")


def _is_png(p):
    return p.exists() and p.read_bytes()[:8] == PNG


def test_pressure_vs_theta(tmp_path, sweep):
    p = plots.plot_pressure_vs_theta(sweep, tmp_path / "p.png", data=([20, 25], [600, 700]))
    assert _is_png(p)


def test_contributions(tmp_path, sweep, transient):
    assert _is_png(plots.plot_contributions_vs_theta(sweep["model"], tmp_path / "c.png"))
    assert _is_png(plots.plot_contributions_vs_t(transient, tmp_path / "ct.png"))


def test_normalised_force(tmp_path, transient):
    p = plots.plot_normalised_force({"22": transient, "arrays": (transient.t, 2 * transient.FN)}, tmp_path / "n.png")
    assert _is_png(p)


def test_control_volume(tmp_path, sweep):
    assert _is_png(plots.plot_control_volume(sweep["model"][3], tmp_path / "cv.png"))


def test_contributions_from_arrays(tmp_path, transient):
    d = {"t": transient.t, "FN": transient.FN, **transient.parts}
    assert _is_png(plots.plot_contributions_vs_t(d, tmp_path / "a.png"))
    assert _is_png(plots.plot_contributions_vs_theta({"theta": [20, 25, 30], "FN_d": [1, 2, 3], "FN": [3, 4, 5]},
                                                     tmp_path / "b.png"))
