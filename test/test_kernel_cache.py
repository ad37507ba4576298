"""numba's cache is kept per version of the whole source (bridge_sim.kernel_cache): a change to
one module must not leave another module's cached kernels running the old code of the first."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

from bridge_sim import kernel_cache

ROOT = Path(__file__).resolve().parents[1]


def test_a_change_to_any_module_gives_a_new_cache_folder(tmp_path):
    copy = tmp_path / "bridge_sim"
    shutil.copytree(kernel_cache.PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = kernel_cache.source_key(copy)
    assert before == kernel_cache.source_key(kernel_cache.PACKAGE)
    target = copy / "integrators.py"
    target.write_text(target.read_text() + "\n# one more line\n")
    assert kernel_cache.source_key(copy) != before
    target.write_text(target.read_text()[: -len("\n# one more line\n")])
    assert kernel_cache.source_key(copy) == before
    (copy / "ros" / "extra.py").write_text("")        # a new module, even an empty one
    assert kernel_cache.source_key(copy) != before


def test_the_users_folder_is_kept_and_otherwise_one_is_chosen(tmp_path):
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "mine")}
    assert kernel_cache.choose(env) == tmp_path / "mine"
    assert env == {"NUMBA_CACHE_DIR": str(tmp_path / "mine")}
    env = {"XDG_CACHE_HOME": str(tmp_path)}
    folder = kernel_cache.choose(env)
    assert folder == tmp_path / "bridge_sim" / "numba" / kernel_cache.source_key()
    assert env["NUMBA_CACHE_DIR"] == str(folder)


def test_numba_uses_the_chosen_folder_for_the_packages_kernels(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    code = ("import numpy as np\n"
            "from bridge_sim import integrators\n"
            "from numba.core import config\n"
            "x = np.ones((2, 3)); b = np.ones((3, 2)); out = np.empty((2, 2))\n"
            "integrators.rowdot_into(x, b, out)\n"
            "print(config.CACHE_DIR)\n")
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    folder = tmp_path / "bridge_sim" / "numba" / kernel_cache.source_key()
    assert out.stdout.strip() == str(folder)
    assert any(p.suffix == ".nbi" and "rowdot_into" in p.name for p in folder.rglob("*")), \
        sorted(p.name for p in folder.rglob("*"))
