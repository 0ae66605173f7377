"""The DEM's incoming flow as the model reads it (wallforce.validation.measurements.incoming_flow): the grains are conserved,
and a dilute sample (a few saltating grains: φ ~ 1e-4, h = area/φ of metres) cannot inflate the depth."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wallforce.validation.measurements import grain_content, incoming_flow, running_mean
from wallforce.validation.runs import Run


def _run(tmp_path, h, u, phi):
    d = tmp_path / "avalanche_32_s9"
    d.mkdir()
    t = 0.002 * np.arange(1, h.size + 1)
    (d / "summary.json").write_text(json.dumps({"case": "avalanche_32", "mode": "avalanche", "seed": 9, "theta_deg": 32,
                                               "results": {"stations": [{"x_m": 0.2}]}}))
    with open(d / "timeseries.csv", "w") as f:
        f.write("t_s,h0_m,u0_m_s,phi0\n")
        for row in zip(t, h, u, phi):
            f.write(",".join(f"{v:.9g}" for v in row) + "\n")
    return Run(name=d.name, path=d, summary=json.loads((d / "summary.json").read_text()))


def test_grains_conserved_and_dilute_samples_harmless(tmp_path):
    n = 500
    rng = np.random.default_rng(0)
    h = 0.005 * (1 + 0.2 * rng.standard_normal(n)).clip(0.5)
    phi = 0.5 + 0.03 * rng.standard_normal(n)
    u = 0.7 + 0.1 * rng.standard_normal(n)
    k = 250
    h[k], phi[k], u[k] = 2.54, 6.3e-5, 0.45  # the sample of avalanche_32_s3 (station 0, t = 1.10 s)
    run = _run(tmp_path, h, u, phi)
    t, hs, us, ph = incoming_flow(run, 0.2, window=0.05)
    a = h * phi
    # the model's grain flux φ h ū equals the DEM's, window by window (running means of a and a u)
    assert np.allclose(ph * hs * us, running_mean(t, a * u, 0.05), rtol=1e-12)
    assert np.allclose(ph * hs, running_mean(t, a, 0.05), rtol=1e-12)
    # the dilute sample carries 1.6e-4 m of grains, not 2.5 m of flow: the depth stays that of the layer
    assert hs.max() < 0.0075
    # reading h itself (the earlier way) would have put ~10 cm of flow at the wall for 0.05 s
    assert running_mean(t, h, 0.05).max() > 0.09


def test_grain_content_nan_is_no_grains(tmp_path):
    h = np.array([0.0, 0.004, np.nan, 0.004])
    phi = np.array([np.nan, 0.5, np.nan, 0.5])
    run = _run(tmp_path, h, np.array([0.0, 0.5, np.nan, 0.5]), phi)
    a, u, _ = grain_content(run.timeseries(), 0)
    assert a.tolist() == pytest.approx([0.0, 0.002, 0.0, 0.002])
    assert np.isfinite(u).all()


def test_converted_series_reads_bit_for_bit_as_before(tmp_path):
    # make.py --rederive-depths (issue 12 item 4) writes a = h φ exactly: the incoming flow, the validation's
    # input, is the same float for float on a series of the old convention and on its conversion
    import importlib.util
    import shutil
    from pathlib import Path

    n = 400
    rng = np.random.default_rng(3)
    h = 0.005 * (1 + 0.2 * rng.standard_normal(n)).clip(0.5)
    phi = 0.5 + 0.03 * rng.standard_normal(n)
    h[:40], phi[:40] = 0.0, np.nan  # before the front
    h[40:60], phi[40:60] = 0.002 + 0.01 * rng.random(20), 1e-3 + 0.05 * rng.random(20)  # the dilute cloud
    h[45] = 0.002  # a cloud sample exactly at the 2 mm of the thick test
    u = 0.7 + 0.1 * rng.standard_normal(n)
    old = _run(tmp_path, h, u, phi)
    s = dict(old.summary, params={"d_mean_m": 1e-3}, conventions={},
             results={"stations": [{"x_m": 0.2, "h_m": 0.005, "phi": 0.5}]})
    (old.path / "summary.json").write_text(json.dumps(s))
    new_dir = tmp_path / "converted" / old.path.name
    shutil.copytree(old.path, new_dir)
    root = Path(__file__).resolve().parents[3]
    spec = importlib.util.spec_from_file_location("dem_ref_make", root / "cases" / "reference" / "dem" / "make.py")
    make = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make)
    assert make.rederive_run(new_dir)
    new = Run(name=new_dir.name, path=new_dir, summary=json.loads((new_dir / "summary.json").read_text()))
    assert "a0_m" in new.timeseries() and not np.array_equal(new.timeseries()["h0_m"][40:60], h[40:60])
    old = Run(name=old.name, path=old.path, summary=s)
    for x, y in zip(incoming_flow(old, 0.2, window=0.05), incoming_flow(new, 0.2, window=0.05)):
        assert np.array_equal(x, y)
    assert np.array_equal(grain_content(old.timeseries(), 0)[0], grain_content(new.timeseries(), 0)[0])
