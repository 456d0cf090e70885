"""Same config, same numbers: bitwise identical results for 1 and 2 threads."""
import numba
import numpy as np
import pytest

from sph.config import Run, validate
from sph.integrate import Stepper
from sph.particles import PERSISTENT_FLOAT
from sph.scenes import build_scene

from ._tiny import tiny


def _run(threads, steps=300, scheme="acoustic", preconditioner=None):
    before = numba.get_num_threads()      # one under pytest-xdist (tests/conftest.py)
    numba.set_num_threads(threads)
    cfg = tiny(scheme)
    if preconditioner:
        cfg["numerics"]["viscous_preconditioner"] = preconditioner
    try:
        run = Run.from_config(validate(cfg))
        sc = build_scene(run.config["scene"], run.phases, run.numerics)
        st = Stepper(sc.particles, run.phases, run.numerics, sc.domain)
        for _ in range(steps):
            st.advance()
        return {k: st.pa.by_pid(k) for k in PERSISTENT_FLOAT}, st
    finally:
        numba.set_num_threads(before)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
def test_bitwise_identical_for_1_and_2_threads(scheme):
    # dual: 40 advection steps of this scene are about as many sub-steps as the 300 steps
    steps = 300 if scheme == "acoustic" else 40
    a, sa = _run(1, steps, scheme)
    b, sb = _run(2, steps, scheme)
    assert sa.nl.builds > 1          # the re-sort and list rebuild were exercised
    assert np.abs(a["u"]).max() > 0  # something moved
    for k in a:
        assert np.array_equal(a[k], b[k]), f"{k} differs between 1 and 2 threads"
    assert sa.t == sb.t


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
def test_multigrid_bitwise_identical_for_1_and_2_threads():
    # the multigrid preconditioner with its coarse correction (parallel V-cycle and
    # coarse-matrix chunks): its sums must not depend on the thread count either
    a, sa = _run(1, 25, "dual", "amg")
    b, sb = _run(2, 25, "dual", "amg")
    pc = sa.viscous_workspace._amg_pc
    assert pc is not None and pc.builds > 0 and pc.chol is not None
    for k in a:
        assert np.array_equal(a[k], b[k]), f"{k} differs between 1 and 2 threads"


def test_repeatable(scheme):
    a, _ = _run(numba.config.NUMBA_NUM_THREADS, steps=20, scheme=scheme)
    b, _ = _run(numba.config.NUMBA_NUM_THREADS, steps=20, scheme=scheme)
    for k in a:
        assert np.array_equal(a[k], b[k])
