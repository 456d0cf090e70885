"""The kernels' disk cache follows the package's sources (sph/_jit.py): numba keys a
cached kernel by its own file's time stamp, not by the formulas it inlines from other
modules, so the cache folder is named by a digest of every source file."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numba

from sph import _jit


def test_the_digest_changes_with_any_source_file(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "a.py").write_text("X = 1\n")
    (pkg / "sub" / "b.py").write_text("Y = 2\n")
    (pkg / "__pycache__").mkdir()
    d0 = _jit.source_digest(pkg)
    assert _jit.source_digest(pkg) == d0                  # stable
    (pkg / "__pycache__" / "c.py").write_text("junk\n")   # caches do not count
    assert _jit.source_digest(pkg) == d0
    (pkg / "sub" / "b.py").write_text("Y = 3\n")          # a formula module changed
    d1 = _jit.source_digest(pkg)
    assert d1 != d0
    (pkg / "sub" / "b.py").rename(pkg / "b.py")           # a file moved
    assert _jit.source_digest(pkg) not in (d0, d1)


def test_kernels_are_cached_under_the_digest_of_the_installed_sources():
    assert numba.config.CACHE_DIR == _jit.cache_dir()
    assert Path(numba.config.CACHE_DIR).name == f"sph-{_jit.source_digest()}"
    base = os.environ.get("NUMBA_CACHE_DIR")
    if base:
        assert Path(numba.config.CACHE_DIR).parent == Path(base)


def test_a_changed_formula_module_is_not_run_from_a_stale_cache(tmp_path):
    # a copy of the package; compile a kernel that inlines a formula of another module,
    # change only that module, and the kernel must give the new value
    pkg = tmp_path / "sph"
    shutil.copytree(_jit.PACKAGE, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    (pkg / "probe_formula.py").write_text(
        "from ._jit import formula\n\n@formula\ndef value(x):\n    return x + 1.0\n")
    (pkg / "probe_kernel.py").write_text(
        "from ._jit import kernel\nfrom .probe_formula import value\n\n"
        "@kernel\ndef run(x):\n    return value(x)\n")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
           "PYTHONPATH": str(tmp_path)}
    probe = "from sph.probe_kernel import run; print(run(1.0))"

    def value():
        out = subprocess.run([sys.executable, "-c", probe], env=env, cwd=tmp_path,
                             capture_output=True, text=True, check=True)
        return float(out.stdout.strip())

    assert value() == 2.0
    assert value() == 2.0                                   # from the cache
    (pkg / "probe_formula.py").write_text(
        "from ._jit import formula\n\n@formula\ndef value(x):\n    return x + 2.0\n")
    assert value() == 3.0
