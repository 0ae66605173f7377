"""Engineering estimates: rule of thumb, hydrostatic, reflected bore."""

import math

import numpy as np
import pytest

import obstacle as ob
from obstacle.estimates import _froude_sq


@pytest.mark.parametrize("Fr", [0.1, 1.0, 3.0, 30.0, 1e3])
def test_bore_ratio_solves_the_jump_condition(Fr):
    r = ob.bore_depth_ratio(Fr)
    assert r > 1 and _froude_sq(r, 1.0) == pytest.approx(Fr**2, rel=1e-12)  # observed <= 1.4e-14


def test_bore_Cd_tends_to_two():
    """C_d = F/(1/2 rho u^2 h) = r^2/Fr^2 -> 2 as Fr -> inf (r ~ sqrt(2) Fr + 1/2 ...).
    Observed C_d - 2: 2.71 (Fr=1), 0.156 (Fr=10), 0.0143 (Fr=100), 0.00142 (Fr=1000): ~ sqrt(2)/Fr."""
    rho, h, th = 1400.0, 0.01, math.radians(30.0)
    gc = 9.81 * math.cos(th)
    cds = []
    for Fr in (1.0, 10.0, 100.0, 1000.0):
        u = Fr * math.sqrt(gc * h)
        cds.append(float(ob.bore_force(rho, h, u, th)) / (0.5 * rho * u**2 * h))
    dev = np.array(cds) - 2
    assert np.all(dev > 0) and np.all(np.diff(dev) < 0)
    assert dev[-1] == pytest.approx(math.sqrt(2) / 1000, rel=0.05)


def test_bore_at_rest_is_hydrostatic():
    th = math.radians(25.0)
    assert float(ob.bore_force(1400.0, 0.02, 0.0, th)) == pytest.approx(float(ob.hydrostatic(1400.0, 0.02, th)))
    assert float(ob.bore_force(1400.0, 0.0, 1.0, th)) == 0.0


def test_estimates_in_results(example, cl):
    s = ob.steady_force(**example, closures=cl)
    s3 = ob.steady_force(**example, closures=cl, Cd=3.0)
    assert s3.estimates["rule_of_thumb"] == pytest.approx(1.5 * s.estimates["rule_of_thumb"])
    assert s.estimates["bore"] > s.estimates["hydrostatic"]
