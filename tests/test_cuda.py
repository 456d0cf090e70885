"""The ``cuda`` backend (`sph.cuda`) without a GPU.

* Its kernels run under numba's CUDA simulator (``NUMBA_ENABLE_CUDASIM=1``, in a
  subprocess: the rest of the suite must not run under the simulator) on a small flume
  (182 particles: walls, reservoir, bed recess, two phases, implicit viscosity,
  consistent shifting, density diffusion) and must agree with the cpu backend to
  round-off in float64, with the same step counts, time-step limits, list rebuilds and
  conjugate-gradient iterations; `run_simulation` on it records what the cpu backend
  records. Other cases (explicit stress operator, inviscid PEC with artificial
  viscosity, a periodic channel with a moving plate; a resumed stepper, a tripped
  guard) are marked slow.
* Where the CUDA toolkit's compiler libraries are installed (not in CI), every kernel is
  compiled to PTX for a real GPU (sm_80) with the argument types the simulator run used,
  which the simulator (plain Python) does not check.
* The clear refusal when numba-cuda or a GPU is missing, and the run-file key.

Tolerance: both backends do the same float64 operations in the same order per row on
the same sorted slots; they differ only by the CPU's fastmath contractions (fused
multiply-adds, reciprocals) against the simulator's plain IEEE arithmetic and by the
summation order of the reductions (blocks against a tree), each a relative 1e-16 of the
terms summed. So each array is compared against the size of one of its terms (`scale`
in `tests/_cuda_sim.py`: the domain length for positions, the largest speed for
velocities, rho |u|/h for the density rate, mu_reg |u|/h for stresses, ...), not its own
maximum, which cancellation makes arbitrarily small (the density rate of a nearly
incompressible flow). Over a few steps the differences pass through the pressure (its
stiffness B = c0^2 rho0/7 is the pressure's scale) and the viscous solve (a 1e4 spread
of viscosity); measured (simulator, this machine): at most 1.2e-15 of the scale on the
default case, 4.5e-15 on the slow ones. We allow 1e-11: over 2000 times that, and far
below any physical difference (one step changes the state by about 1e-4 of its scale).
"""
import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

from sph.config import ConfigError, validate

from ._tiny import tiny

ROOT = Path(__file__).resolve().parents[1]
RTOL = 1e-11

try:
    import numba.cuda  # noqa: F401
    HAVE_NUMBA_CUDA = True
except ImportError:
    HAVE_NUMBA_CUDA = False

needs_numba_cuda = pytest.mark.skipif(
    not HAVE_NUMBA_CUDA, reason="numba-cuda is not installed (pip install -e '.[gpu]')")


def _simulate(tmp, *cases):
    out = tmp / "sim.json"
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1")
    r = subprocess.run([sys.executable, "-m", "tests._cuda_sim", str(out), *cases],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=1800)
    assert r.returncode == 0, r.stderr[-4000:]
    return json.loads(out.read_text()), Path(str(out) + ".signatures.pkl")


def _check_agreement(res):
    cpu, gpu = res["cpu"], res["cuda"]
    assert gpu["device"] == "numba CUDA simulator"
    for key in ("t", "steps", "builds", "dt_active", "substeps", "dt_advection_active",
                "viscous", "particles", "n_fluid", "n_out", "front"):
        assert cpu[key] == gpu[key], key
    for name, diff in res["max_abs_diff"].items():
        assert diff <= RTOL * res["scale"][name], (name, diff, res["scale"][name])


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    if not HAVE_NUMBA_CUDA:
        pytest.skip("numba-cuda is not installed (pip install -e '.[gpu]')")
    return _simulate(tmp_path_factory.mktemp("cudasim"), "flume", "flume-dual", "run")


@needs_numba_cuda
@pytest.mark.parametrize("case", ["flume", "flume-dual"])
def test_simulated_kernels_agree_with_cpu(simulated, case):
    res, _ = simulated
    _check_agreement(res[case])
    assert res[case]["cuda"]["viscous"]["iterations_total"] > 0
    if case == "flume-dual":
        assert res[case]["cuda"]["substeps"] >= 5 * res[case]["cuda"]["steps"]


@needs_numba_cuda
def test_run_json_records_the_same_on_cuda(simulated):
    rec = simulated[0]["run"]
    assert rec["status"] == "completed"
    assert rec["backend"] == "cuda" and rec["device"] == "numba CUDA simulator"
    assert rec["steps"] == 2 and sum(rec["dt_active_limit_counts"].values()) == 2
    assert set(rec["timers_seconds"]) == {"neighbours", "pairs", "integration",
                                          "viscous solve"}
    assert rec["viscous_solver"]["solves"] == 2
    assert rec["neighbour_builds"] >= 1


@pytest.mark.slow
@needs_numba_cuda
def test_simulated_kernels_agree_other_options(tmp_path):
    cases = ("flume-explicit-stress", "flume-dual-explicit", "flume-pec-inviscid",
             "flume-dual-delta-plus", "channel")
    res, _ = _simulate(tmp_path, *cases, "resume-guard")
    for c in cases:
        _check_agreement(res[c])
    # a resumed run (the checkpoint's list restored on the host, then uploaded) goes on
    # bitwise; a tripped guard is reported by the CPU code with the particle
    rg = res["resume-guard"]
    assert rg["bitwise"] and rg["bitwise_dual"]
    assert rg["guard"]["guard"] == "density out of range"
    assert rg["guard"]["particle"] == rg["guard"]["expected_particle"]


_PTX = """
import pickle, sys, types
import numba.cuda.dispatcher as disp
from numba import cuda
try:
    cuda.compile_ptx(lambda: None, (), cc=(8, 0))
except Exception as exc:
    print(f"no CUDA compiler libraries: {exc}"[:300]); sys.exit(77)
# no GPU: device functions are compiled for sm_80 instead of the current device's
disp.get_current_device = lambda: types.SimpleNamespace(compute_capability=(8, 0))
from sph import _cuda_kernels, cuda as sc
k = sc.kernels()
bad = []
for name, sigs in sorted(pickle.load(open(sys.argv[1], "rb")).items()):
    fn = k.row[name[:-5]] if name.endswith("_cuda") else getattr(_cuda_kernels, name)
    for sig in sigs:
        try:
            cuda.compile_ptx(fn.py_func, sig, cc=(8, 0))
        except Exception as exc:
            bad.append(f"{name}{sig}: {exc}")
print(len(bad), "failures"); print(*bad, sep="\\n"); sys.exit(1 if bad else 0)
"""


@needs_numba_cuda
def test_kernels_compile_for_a_gpu(simulated):
    sigs = simulated[1]
    assert len(pickle.load(open(sigs, "rb"))) >= 30
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_ENABLE_CUDASIM"}
    r = subprocess.run([sys.executable, "-c", _PTX, str(sigs)], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=900)
    if r.returncode == 77:
        pytest.skip(r.stdout.strip())
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]


# -- the backend choice and its refusals --------------------------------------------------

def test_backend_key_default_and_values():
    assert validate(tiny())["backend"] == "cpu"
    assert validate(dict(tiny(), backend="cuda"))["backend"] == "cuda"
    with pytest.raises(ConfigError, match="backend"):
        validate(dict(tiny(), backend="gpu"))


def test_cuda_without_numba_cuda_says_how_to_install():
    code = ("import sys; sys.modules['numba.cuda'] = None\n"
            "from sph.cuda import BackendUnavailable, require\n"
            "try:\n    require()\nexcept BackendUnavailable as e:\n    print(e)\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "needs numba-cuda" in r.stdout and "sph-entrainment[gpu]" in r.stdout


def test_cuda_without_gpu_fails_clearly(tmp_path, capsys):
    """Here (no GPU; numba-cuda installed or not) ``sph run`` with ``backend: cuda``
    stops at once, exit code 2, with the reason; the cpu backend still runs."""
    from sph.cuda import BackendUnavailable, require
    try:
        require()
    except BackendUnavailable:
        pass
    else:
        pytest.skip("a CUDA GPU is available here")
    import yaml

    from sph.cli import main
    f = tmp_path / "run.yaml"
    f.write_text(yaml.safe_dump(dict(tiny(t_end=0.001, output_interval=0.001),
                                     backend="cuda")))
    assert main(["run", str(f), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "backend 'cuda'" in err
    assert ("no CUDA GPU found" in err) or ("needs numba-cuda" in err)
    assert main(["bench", "--backend", "cuda", "--scene", "film-cap"]) == 2
    assert "backend 'cuda'" in capsys.readouterr().err
    f.write_text(yaml.safe_dump(tiny(t_end=0.001, output_interval=0.001)))
    assert main(["run", str(f), "-o", str(tmp_path / "cpu")]) == 0
    rec = json.loads((tmp_path / "cpu" / "run.json").read_text())
    assert rec["backend"] == "cpu" and rec["config"]["backend"] == "cpu"
