"""Where numba keeps the compiled kernels: one folder per version of bridge_sim's source.

numba's ``cache=True`` keys a cached function on its own file only. A kernel that calls a kernel of
another module compiles the callee into itself, so after a change to, say, integrators.py alone,
a cached caller in coupling.py would go on running the old callee: a silent wrong answer (seen
on 17 December 2026 after a change to ``integrators.rowdot_into``). So, unless the user chose a
folder with ``NUMBA_CACHE_DIR``, every kernel of this package is cached under a folder named by a
hash of the whole package's source, and any change to any module starts from a clean cache.
"""
import hashlib
import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent


def source_key(root=PACKAGE):
    """16 hex digits of SHA-256 over every .py file under ``root`` (relative path and bytes)."""
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def cache_root(environ=os.environ):
    """The user's cache folder for bridge_sim ($XDG_CACHE_HOME or ~/.cache)."""
    base = environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "bridge_sim" / "numba"


def choose(environ=os.environ):
    """Set NUMBA_CACHE_DIR to this source's folder unless the user set one; returns the folder.
    Must run before numba reads its configuration (bridge_sim/__init__.py calls it first): if the
    program imported numba before bridge_sim, numba keeps the folder it chose then."""
    if environ.get("NUMBA_CACHE_DIR"):
        return Path(environ["NUMBA_CACHE_DIR"])
    folder = cache_root(environ) / source_key()
    environ["NUMBA_CACHE_DIR"] = str(folder)
    return folder
