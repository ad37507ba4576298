"""bridge_sim: coupled train/bridge dynamics and impact factors after AAR report R-447 (1981)."""

__version__ = "0.1.0"
