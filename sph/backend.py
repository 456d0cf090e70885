"""Choice of the backend that runs the step: ``cpu`` (numba, `sph.integrate.Stepper`) or
``cuda`` (numba-cuda on an NVIDIA GPU, `sph.cuda.CudaStepper`); the run-file key
``backend`` and ``sph bench --backend``."""
from __future__ import annotations

BACKENDS = ("cpu", "cuda")


def make_stepper(backend: str, *args, **kwargs):
    """A stepper of ``backend`` (arguments of `sph.integrate.Stepper`). ``cuda`` raises
    `sph.cuda.BackendUnavailable` (a `RuntimeError`) with the reason where numba-cuda or
    a GPU is missing."""
    if backend == "cpu":
        from .integrate import Stepper
        return Stepper(*args, **kwargs)
    if backend == "cuda":
        from .cuda import CudaStepper
        return CudaStepper(*args, **kwargs)
    raise ValueError(f"unknown backend {backend!r}; allowed: {', '.join(BACKENDS)}")
