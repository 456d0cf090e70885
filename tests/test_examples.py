"""Every example run file under config/scenes/ and config/flume/ is valid and builds its
scene; the resolution presets merge into a run file."""
from pathlib import Path

import pytest

from sph.config import Run, load
from sph.scenes import build_scene
from sph.soundspeed import resolve

CONFIG = Path(__file__).parents[1] / "config"
FILES = sorted([*(CONFIG / "scenes").glob("*.yaml"), *(CONFIG / "flume").glob("[!_]*.yaml")])


def test_there_are_examples():
    assert len(FILES) >= 6


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_example_is_valid(path):
    run = Run.from_config(load(path))
    run, _ = resolve(run.config, run, lambda r: build_scene(
        r.config["scene"], r.phases, r.numerics).particles)    # c0: auto (the presets)
    assert run.numerics.c0 > 0.0
    scene = build_scene(run.config["scene"], run.phases, run.numerics)
    assert scene.particles.n_fluid > 0 and scene.particles.n_wall > 0


@pytest.mark.parametrize("preset, dp, h_over_dp", [("coarse", 0.004, 1.3),
                                                    ("medium", 0.002, 1.3),
                                                    ("paper", 0.0005, 2.8)])
def test_presets_merge_under_a_run_file(tmp_path, preset, dp, h_over_dp):
    run_file = tmp_path / "run.yaml"
    text = (CONFIG / "flume" / "dambreak.yaml").read_text()
    text = text.replace("../presets/coarse.yaml", str(CONFIG / "presets" / f"{preset}.yaml"))
    run_file.write_text(text + "numerics: {c0: 30.0}\n")     # the run file's key wins
    cfg = load(run_file)
    assert cfg["numerics"]["dp"] == dp and cfg["numerics"]["h_over_dp"] == h_over_dp
    assert cfg["numerics"]["c0"] == 30.0
    assert cfg["preset"].endswith(f"{preset}.yaml")
