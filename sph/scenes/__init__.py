"""Scene builders: each turns the ``scene`` block of a run file into particles and a domain.

A builder is ``build(params, phases, numerics) -> Scene``. The study's flume is
`sph.scenes.flume`; validation scenes live in `sph.scenes.validation`; geometry helpers
(fluid lattices, wall layers, hydrostatic start) in `sph.scenes.geometry`.
"""
from .flume import flume
from .geometry import Scene
from .validation import BUILDERS as _VALIDATION

BUILDERS = {**_VALIDATION, "flume": flume}

__all__ = ["Scene", "BUILDERS", "build_scene"]


def build_scene(params: dict, phases, numerics) -> Scene:
    """Build the scene described by ``params`` (its ``type`` picks the builder)."""
    if not numerics.c0 > 0.0:
        raise ValueError("numerics.c0 is not resolved (c0: auto): resolve it from the scene "
                         "first with sph.soundspeed.resolve")
    kind = params["type"]
    try:
        builder = BUILDERS[kind]
    except KeyError:
        raise ValueError(f"unknown scene type {kind!r}; allowed: {', '.join(BUILDERS)}") from None
    return builder(params, phases, numerics)
