"""Pins the DEM trajectory bit for bit (issue 12 item 5): the committed reference runs (cases/reference/dem/) must
stay reproducible from their command, so a kernel change must sum every force in the same order with the same
floating-point operations. The digests and values below were recorded with the kernel of commit 878bb9f (the
one that made the reference runs; frozen copy: benchmarks/_dem_kernels_ref.py). A change that moves any bit of
a position, velocity, spin, contact history or measured force fails here; benchmarks/bench_dem_ab.py checks the
same on larger systems against the frozen copy.
"""
import hashlib

import numpy as np

from dem.build import open_gate, periodic_chute, reservoir_chute


def _digest(s, fseg, fgrp):
    """sha256 of the state, the last chunk's forces and the histories of the pairs in contact (i, j, ξ): the
    latter does not depend on which pairs out of contact the neighbour list holds."""
    h = hashlib.sha256()
    start, nj, shift, hist, ss, sl, shh = s._lists
    ii = np.repeat(np.arange(s.n), np.diff(start))
    si = np.repeat(np.arange(s.n), np.diff(ss))
    c = hist != 0
    cs = shh != 0
    for a in (s.x, s.y, s.vx, s.vy, s.w, ii[c], nj[c], hist[c], si[cs], sl[cs], shh[cs], fseg, fgrp,
              s.last_frozen_force):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def test_periodic_chute_with_frozen_wall_bit_for_bit():
    s = periodic_chute(3, 300, 40, 26.0, wall_height_d=4)
    for _ in range(5):
        fseg, fgrp = s.step(6000)
    assert (s.n, s.n_steps, s.n_contacts) == (344, 30000, 82)
    assert s.x[44] == 0.0026163519967725606
    assert s.vy[194] == -0.006703739959239397
    assert s.w[343] == 30.35175201159328
    assert _digest(s, fseg, fgrp) == "5652f03e3ba977515f3fd2b3152882848c77975d343ffc4e1182d008dcba6f01"


def test_reservoir_with_segments_bit_for_bit():
    s = reservoir_chute(2, 30.0, 40, 12, 10, gate_aperture_d=5, wall_height_d=3, wall_x_d=20)
    s.step(20000)
    open_gate(s)
    for _ in range(3):
        fseg, fgrp = s.step(5000)
    assert (s.n, s.n_steps, s.n_contacts) == (115, 35000, 15)
    assert np.any(s._lists[6] != 0.0)  # grain-segment contacts carry a history
    assert s.x[52] == -0.010133001380334225
    assert s.vy[83] == 0.029899945039224204
    assert s.w[114] == 155.53836273429246
    assert _digest(s, fseg, fgrp) == "10885a28349543a015662fc841bb396d08a4ff820318ed1a991ecfd76c640bef"
