"""bridge_sim: coupled train/bridge dynamics and impact factors after AAR report R-447 (1981)."""
from . import kernel_cache as _kernel_cache

__version__ = "0.1.0"

# Before any module compiles a kernel: one numba cache folder per version of the source.
_kernel_cache.choose()
