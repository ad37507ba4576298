"""Impact factors (R-447 §5): Λd = Γd / Γsm and I = max|Λd| − 1.

Computed for the positive and the negative extreme separately: a diagonal whose static force
ranges from +3970 to −166 psi (Table 3, member 22) has a tension impact against +3970 and a
compression impact against −166; the table prints the larger. Where the static extreme of a sign
is (numerically) zero, that sign's impact is undefined (NaN).
"""
import numpy as np


def impact(dyn_max, dyn_min, st_max, st_min, rel_tol=1e-6):
    """Return (I_positive, I_negative, I_governing) arrays; NaN where undefined."""
    dyn_max, dyn_min = np.asarray(dyn_max, float), np.asarray(dyn_min, float)
    st_max, st_min = np.asarray(st_max, float), np.asarray(st_min, float)
    scale = np.maximum(np.abs(st_max), np.abs(st_min))
    tiny = rel_tol * np.maximum(scale, np.finfo(float).tiny)
    with np.errstate(divide="ignore", invalid="ignore"):
        pos = np.where(st_max > tiny, dyn_max / st_max - 1.0, np.nan)
        neg = np.where(st_min < -tiny, dyn_min / st_min - 1.0, np.nan)
    gov = np.fmax(pos, neg)
    return pos, neg, gov


class ImpactMonitor:
    """Running impact envelopes, step by step, for any stream of responses (live, replayed or measured).

    Takes in: responses (n_out,) per step.  Gives out: running max/min and impacts against a static reference.
    """

    def __init__(self, static_max, static_min):
        self.static_max = np.asarray(static_max, float)
        self.static_min = np.asarray(static_min, float)
        self.dyn_max = np.full(self.static_max.shape, -np.inf)
        self.dyn_min = np.full(self.static_max.shape, np.inf)
        self.steps = 0

    def update(self, values):
        values = np.asarray(values, float)
        np.maximum(self.dyn_max, values, out=self.dyn_max)
        np.minimum(self.dyn_min, values, out=self.dyn_min)
        self.steps += 1

    def impacts(self):
        return impact(self.dyn_max, self.dyn_min, self.static_max, self.static_min)
