"""The searches that chose the calibration's parameters (``--fit``)."""
import numpy as np
from scipy.optimize import brentq, least_squares

from .model import (DEVILS, DEVILS_CURVE, PRIEST, PRIEST_DEPTH_FT, TABLE7, derive, devils_geometry, priest_geometry,
                    priest_geometry_vertical_end_posts, results, targets, with_car)
from .model import IN


def fit_car(train):
    geom = priest_geometry(PRIEST_DEPTH_FT)

    def ratio(axle_kip):
        fmax, fmin = derive(geom, with_car(train, axle_kip), PRIEST)[3]
        return fmin[21] / fmax[21] - PRIEST["reversal"]["22"] / PRIEST["stress"]["22"]
    return brentq(ratio, 40.0, 75.0, xtol=1e-4)


def fit_depth(train):
    def miss(depth):
        _, model, st, _ = derive(priest_geometry(depth), train, PRIEST)
        return st.joint_max[model.joint_ids.index("4")] / IN - PRIEST["deflection"]["4"]
    return brentq(miss, 20.0, 45.0, xtol=1e-4)


def fit_depth_vertical_end_posts(train):
    """The depth of the 18-joint reading that brings node 4 closest to Table 3 (no depth reaches it)."""
    from scipy.optimize import minimize_scalar

    def miss(depth):
        _, model, st, _ = derive(priest_geometry_vertical_end_posts(depth), train, PRIEST)
        return abs(st.joint_max[model.joint_ids.index("4")] / IN - PRIEST["deflection"]["4"])
    return float(minimize_scalar(miss, bounds=(25.0, 90.0), method="bounded", options={"xatol": 1e-3}).x)


def hanger_panel(limit_percent=None, plane_spacing_ft=None):
    """The panel L (ft) for which the AREA hanger limit 40 - 3 L^2/1600 + 100/S is Table 7's value (by
    default Devil's River's, on its truss spacing S)."""
    limit_percent = TABLE7["Devil's River"]["hanger"] if limit_percent is None else limit_percent
    spacing = DEVILS["plane_spacing"] if plane_spacing_ft is None else plane_spacing_ft
    return float(np.sqrt(max(0.0, (40 + 100 / spacing - limit_percent) * 1600 / 3)))


def span_range(limit_percent, plane_spacing_ft):
    """The spans S (ft) for which the AREA main-member limit 16 + 600/(S - 30) + 100/S_t prints as
    ``limit_percent`` to one decimal."""
    lo, hi = (30 + 600 / (limit_percent + d - 16 - 100 / plane_spacing_ft) for d in (0.05, -0.05))
    return lo, hi


def fit_panels():
    """Step 4: ten equal panels whose span gives Table 7's main-member limit and whose panel gives its
    hanger limit; the span in the middle of the overlap, rounded to 0.5 ft."""
    s_lo, s_hi = span_range(TABLE7["Devil's River"]["bottom_chord"], DEVILS["plane_spacing"])
    p_lo, p_hi = (hanger_panel(TABLE7["Devil's River"]["hanger"] + d) for d in (0.05, -0.05))
    lo, hi = max(s_lo, 10 * p_lo), min(s_hi, 10 * p_hi)
    return (round((lo + hi) / 2 * 2) / 2 / 10,) * 5, (lo, hi)


def fit_curve(train, panels):
    t = targets(DEVILS)
    keys = [k for k in t if k.startswith("n")] + ["m30-"]

    def residual(p):
        _, model, st, _ = derive(devils_geometry(*p, panels), train, DEVILS)
        r = results(model, st, DEVILS)
        return [(r[k] - t[k]) / t[k] for k in keys]
    x0 = [DEVILS_CURVE["h1"], DEVILS_CURVE["h5"], DEVILS_CURVE["q"]]
    sol = least_squares(residual, x0, bounds=([20, 30, 1.0], [60, 80, 6.0]), diff_step=1e-3, xtol=1e-6)
    return sol.x
