import pytest

BASE_CASE = """\
[case]
name = "t"
description = "a small test scene"

[slope]
theta_deg = 28.0
length_m = 1.2

[material]
rho_p = 2450.0
phi = 0.5

[rheology]
law = "pouliquen"
set = "dem2d_provisional"

[release]
kind = "block"
x_start_m = 0.0
x_end_m = 0.15
depth_m = 0.03

[wall]
x_m = 0.6
height_m = "h_max"

[numerics]
dx_m = 0.01
t_end_s = 1.5
order = 2

[output]
n_frames = 20
plots = false
report = false
"""


@pytest.fixture
def base_case_text():
    return BASE_CASE


@pytest.fixture
def write_case(tmp_path):
    def _write(text, name="case.toml"):
        p = tmp_path / name
        if isinstance(text, bytes):
            p.write_bytes(text)
        else:
            p.write_text(text, encoding="utf-8")
        return p
    return _write
