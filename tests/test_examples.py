"""Every example run file under config/scenes/ is valid and builds its scene."""
from pathlib import Path

import pytest

from sph.config import Run, load
from sph.scenes import build_scene

FILES = sorted((Path(__file__).parents[1] / "config" / "scenes").glob("*.yaml"))


def test_there_are_examples():
    assert len(FILES) >= 6


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_example_is_valid(path):
    run = Run.from_config(load(path))
    scene = build_scene(run.config["scene"], run.phases, run.numerics)
    assert scene.particles.n_fluid > 0 and scene.particles.n_wall > 0
