"""Track irregularity: the vertical profile of each rail under every wheel (R-447 §1 names it as the
impact source the report left out).

A track's ``irregularity:`` gives the two rails' vertical profiles, up positive, as a *mean
profile* m(x) and a *cross-level* c(x) = r_far − r_near (positive raises the far-plane rail, as a
positive roll does): r_near = m − c/2, r_far = m + c/2, and a wheel on the track centreline (a
sprung mass) rides m. It applies to the approach and to the span alike; off the span the wheels
ride it on rigid ground. Four models:

* ``fra``: the FRA track classes 1–6 in the forms of Garg & Dukkipati (1984), *Dynamics of Railway
  Vehicle Systems*, Academic Press, §4.3, eqs. 4.6 and 4.8, with the FRA class constants of their
  Table 4.1 (after Hamid & Yang, 1981, FRA/ORD-81/44; k = 0.25):

      vertical profile  S_v(Ω) = k A_v Ω_c² / (Ω² (Ω² + Ω_c²))
      cross-level       S_c(Ω) = 4 k A_v Ω_c² / ((Ω² + Ω_c²)(Ω² + Ω_s²))

  in cm²/(rad/m) with A_v in cm²·rad/m and Ω, Ω_c, Ω_s in rad/m (converted to m² here).
* ``german``: the German high- and low-disturbance spectra (as given by Zhai, *Vehicle–Track
  Coupled Dynamics*, Springer 2020, §2.4.3, eqs. 2.41 and 2.43, b = 0.75 m):

      vertical profile  S_v(Ω) = A_v Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²))
      cross-level       S_c(Ω) = (A_v / b²) Ω_c² Ω² / ((Ω² + Ω_r²)(Ω² + Ω_c²)(Ω² + Ω_s²))   [rad²/(rad/m)]

  in m²/(rad/m) with A_v in m·rad; the cross-level, an angle there, is used as the elevation
  difference 2b·angle, whose PSD 4 b² S_c no longer depends on b.
* ``measured``: a CSV of chainage and left (near-plane) and right (far-plane) rail elevation, units
  in its header, through a cubic spline; the best-fit straight line of the mean profile (the grade)
  is removed from both rails.
* ``harmonic``: m = a cos(2πx/λ), c = a_c cos(2πx/λ), for tests and resonance studies.

Consistency of the rails. Each PSD here is one-sided in Ω: the variance is ∫ S dΩ. In both
spectral families S_c / S_v = 4 Ω² / (Ω² + Ω_s²) < 4, so the mean profile can be given the PSD
S_m = S_v − S_c / 4 = S_v Ω_s² / (Ω² + Ω_s²) ≥ 0, and m and c are generated independently. Then
each rail, m ± c/2, has the PSD S_m + S_c / 4 = S_v exactly, and their difference has S_c: the
vertical profile of every rail and the cross-level both have their target spectra.

Realisations (spectral representation, Shinozuka & Jan 1972): m(x) = Σ_k a_k cos(Ω_k x + φ_k) over
Ω_k = k ΔΩ inside the band [2π/λ_max, 2π/λ_min], a_k² / 2 the PSD's integral over the bin of Ω_k
cut to the band (so the variance over a period is the PSD's integral over the band exactly), the
phases φ_k uniform on [0, 2π) from numpy's PCG64 Generator seeded with the scenario's seed: first
the mean profile's phases, then the cross-level's. The result depends only on the seed, the PSD,
the band and the period 2π/ΔΩ (the larger of 16 λ_max and the track covered, rounded up to a power
of two metres), never on the machine or on how many workers run cases. The sums are evaluated once
on a grid (inverse FFT, spacing λ_min/16 or finer) with their first three derivatives, exactly; the
step then needs a cubic Hermite interpolation per wheel.

What the time step resolves: the shortest wave under the wheels (a harmonic's wavelength, the
band's shortest, twice a measured file's closest spacing) must span STEPS_PER_WAVELENGTH = 20 steps
of travel v·dt at every case's own dt (check_resolution, in coupling's set-up: the dts it checks are
the ones the cases run with). An unresolved band is refused, not cut: its tail carries little of
the profile's variance but most of its curvature's, the wheels' forcing. A grid that would not fit
the memory budget is refused before it is made (profile_bytes, budget.check_profiles).

The profile is zero outside [span start − approach, span end + approach] and blends in over
``taper`` at both ends of that window (a C² quintic ramp), so a train that starts on the approach
starts on straight, level rail in static equilibrium.

At each wheel i, moving at speed v in direction d (±1): r_i = r(x_i), ṙ_i = d v r'(x_i),
r̈_i = v² r''(x_i). The bridge side owns the track: the wheel kinematics it hands out are
(v_b + r, v̇_b + ṙ, v̈_b + r̈) (eqs. 2–5 with yb ± … − (vb + r)), and the unsprung masses' known
forcing M_u r̈ is added to the contact forces it applies (exchange.Exchange.wheel_motion and
.advance, the one step every driver runs; eq. 6 in coupling.run_monolithic).
"""
import csv
import functools
import math
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.fft
from numba import njit

from .errors import InputError

MODELS = ("none", "fra", "german", "measured", "harmonic")

# Garg & Dukkipati (1984) Table 4.1, FRA classes: A_v (cm² rad/m), Ω_s (rad/m), Ω_c (rad/m).
FRA = {1: (1.2107, 0.6046, 0.8245), 2: (1.0181, 0.9308, 0.8245), 3: (0.6816, 0.8520, 0.8245),
       4: (0.5376, 1.1312, 0.8245), 5: (0.2095, 0.8209, 0.8245), 6: (0.0339, 0.4380, 0.8245)}
FRA_K = 0.25
# German spectra (Zhai 2020, Table 2.6): A_v (m rad), Ω_r, Ω_s, Ω_c (rad/m).
GERMAN = {"low": (4.032e-7, 0.0206, 0.4380, 0.8246), "high": (1.080e-6, 0.0206, 0.4380, 0.8246)}

DEFAULT_BAND = (1.0, 100.0)      # m, shortest and longest wavelength
DEFAULT_APPROACH = 100.0         # m of approach before (and after) the span
DEFAULT_TAPER = 20.0             # m over which the profile blends in at the far end of the approach
POINTS_PER_WAVELENGTH = 16       # grid of a random profile: λ_min / 16 or finer
HARMONIC_POINTS = 64


# ---------------------------------------------------------------- spectra
def fra_psd(omega, track_class):
    """(S_v, S_c) of FRA class 1–6 at Ω (rad/m), each in m²/(rad/m), one-sided (Garg & Dukkipati)."""
    A, Ws, Wc = FRA[int(track_class)]
    w2 = np.asarray(omega, float) ** 2
    Sv = FRA_K * A * Wc ** 2 / (w2 * (w2 + Wc ** 2))
    Sc = 4.0 * FRA_K * A * Wc ** 2 / ((w2 + Wc ** 2) * (w2 + Ws ** 2))
    return 1e-4 * Sv, 1e-4 * Sc


def german_psd(omega, level):
    """(S_v, S_c) of the German low / high disturbance spectra at Ω (rad/m), m²/(rad/m); S_c is the
    PSD of the elevation difference of the rails, 4 b² times the cross-level angle's."""
    A, Wr, Ws, Wc = GERMAN[level]
    w2 = np.asarray(omega, float) ** 2
    Sv = A * Wc ** 2 / ((w2 + Wr ** 2) * (w2 + Wc ** 2))
    Sc = 4.0 * A * Wc ** 2 * w2 / ((w2 + Wr ** 2) * (w2 + Wc ** 2) * (w2 + Ws ** 2))
    return Sv, Sc


# ---------------------------------------------------------------- scenario keys
@dataclass
class IrregularitySpec:
    model: str                     # fra | german | measured | harmonic
    track_class: object = None     # fra: 1..6; german: "low" | "high"
    seed: int = 0
    band: tuple = DEFAULT_BAND     # (λ_min, λ_max), m
    approach: float = DEFAULT_APPROACH
    taper: float = DEFAULT_TAPER
    file: str = None               # measured: the CSV
    amplitude: float = 0.0         # harmonic: mean-profile amplitude, m
    cross_level: float = 0.0       # harmonic: cross-level amplitude (far − near), m
    wavelength: float = None       # harmonic, m
    data: tuple = field(default=None, repr=False)   # measured: (chainage, left, right), m
    where: tuple = field(default=None, repr=False, compare=False)   # (scenario file, key) it was given at

    def describe(self, seed=None):
        """One line naming the realisation: model, class, seed, band (what reproduces it)."""
        lo, hi = self.band
        if self.model in ("fra", "german"):
            name = f"FRA class {self.track_class}" if self.model == "fra" else f"German {self.track_class} disturbance"
            text = f"{name}, seed {self.seed if seed is None else seed}, band {lo:g}-{hi:g} m"
        elif self.model == "harmonic":
            text = (f"harmonic, amplitude {self.amplitude:g} m, cross-level {self.cross_level:g} m, "
                    f"wavelength {self.wavelength:g} m")
        else:
            text = f"measured, {self.file}"
        return f"{text}, approach {self.approach:g} m, taper {self.taper:g} m"


def parse_irregularity(raw, where, span=None):
    """A track's ``irregularity:`` mapping -> IrregularitySpec, or None (absent or model: none).
    `where` = (scenario file, key); `span` = (x of the first, of the last deck joint) lets a measured
    file be checked to cover the approach and span."""
    if raw is None:
        return None
    from .sections import Section
    file, key = where
    s = Section(raw, file, key)
    model = s.choice("model", MODELS)
    if model == "none":
        s.done()
        return None
    spec = IrregularitySpec(model, where=(file, key))
    spec.approach = s.q("approach", "length", default=DEFAULT_APPROACH, nonnegative=True)
    spec.taper = s.q("taper", "length", default=min(DEFAULT_TAPER, spec.approach), nonnegative=True)
    if spec.taper > spec.approach:
        raise InputError(file, s.key("taper"), f"{spec.taper:g} m is longer than the approach ({spec.approach:g} m)")
    if model in ("fra", "german"):
        spec.track_class = _track_class(s, model)
        spec.seed = _seed(s)
        spec.band = _band(s)
    elif model == "harmonic":
        spec.amplitude = s.q("amplitude", "length")
        spec.cross_level = s.q("cross_level", "length", default=0.0)
        spec.wavelength = s.q("wavelength", "length", positive=True)
    else:
        ref = s.text("file")
        path = Path(ref) if Path(ref).is_absolute() else Path(file).resolve().parent / ref
        if not path.is_file():
            raise InputError(file, s.key("file"), f"no measured profile {ref!r} (looked for {path})")
        spec.file = str(path)
        spec.data = read_profile_csv(path)
        if span is not None:
            check_coverage(spec, span, s.where("file"))
    s.done()
    return spec


def _track_class(s, model):
    value = s.raw("class")
    if model == "fra":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value not in FRA:
            raise InputError(s.file, s.key("class"), f"unknown FRA track class {value!r} (known: 1, 2, 3, 4, 5, 6)")
        return int(value)
    if value not in GERMAN:
        raise InputError(s.file, s.key("class"), f"unknown German spectrum {value!r} (known: low, high)")
    return value


def _seed(s):
    value = s.raw("seed", 0)
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(s.file, s.key("seed"), f"expected a whole number >= 0, got {value!r}")
    if value < 0:
        raise InputError(s.file, s.key("seed"), f"must not be negative, got {value!r}")
    return int(value)


def _band(s):
    raw = s.raw("band", None)
    if raw is None:
        return DEFAULT_BAND
    if not isinstance(raw, list) or len(raw) != 2:
        raise InputError(s.file, s.key("band"), f"expected two wavelengths [shortest, longest], got {raw!r}")
    lo, hi = s.qlist("band", "length", positive=True)
    if lo >= hi:
        raise InputError(s.file, s.key("band"), f"the shortest wavelength ({lo:g} m) must be below the longest "
                                                f"({hi:g} m)")
    return (lo, hi)


def read_profile_csv(path):
    """(chainage, left, right) in m from a CSV whose header names `chainage [unit]`, `left [unit]`,
    `right [unit]` (any length units); monotone chainage (a decreasing file is reversed)."""
    from .units import quantity
    path = Path(path)
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = [r for r in csv.reader(f) if r and any(c.strip() for c in r)]
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(path, "file", f"cannot read the file: {e}") from None
    if not rows:
        raise InputError(path, "line 1", "no header: expected 'chainage [unit], left [unit], right [unit]'")
    head = [c.strip() for c in rows[0]]
    names = [h.split("[")[0].strip().lower() for h in head]
    if names != ["chainage", "left", "right"]:
        raise InputError(path, "line 1", f"expected the columns 'chainage [unit], left [unit], right [unit]', got {head}")
    scale = []
    for h in head:
        if "[" not in h or not h.endswith("]"):
            raise InputError(path, "line 1", f"column {h!r} gives no unit (write it as '{h} [mm]')")
        unit = h[h.index("[") + 1:-1].strip()
        scale.append(quantity(f"1 {unit}", "length", (path, f"line 1, column {h!r}")))
    if len(rows) < 2:
        raise InputError(path, "line 2", "no rows (a profile needs at least two)")
    data = np.empty((len(rows) - 1, 3))
    for i, r in enumerate(rows[1:]):
        if len(r) != 3:
            raise InputError(path, f"line {i + 2}", f"expected 3 values, got {len(r)}")
        try:
            data[i] = [float(v) for v in r]
        except ValueError:
            raise InputError(path, f"line {i + 2}", f"not a number: {r}") from None
        if not np.all(np.isfinite(data[i])):
            raise InputError(path, f"line {i + 2}", f"NaN or infinite value: {r}")
    if data.shape[0] < 2:
        raise InputError(path, "line 3", "only one row (a profile needs at least two)")
    data *= np.array(scale)
    ch = data[:, 0]
    step = np.diff(ch)
    sign = 1.0 if step[0] > 0 else -1.0
    bad = np.nonzero(~(sign * step > 0))[0]
    if bad.size:
        j = int(bad[0]) + 1
        raise InputError(path, f"line {j + 2}", f"chainage {ch[j]:g} m after {ch[j - 1]:g} m: the chainage must "
                                                "increase (or decrease) monotonically")
    if sign < 0:
        data = data[::-1]
    return data[:, 0].copy(), data[:, 1].copy(), data[:, 2].copy()


def window(spec, span):
    """[x_lo, x_hi] of the track carrying the profile: the span with an approach on either side."""
    return span[0] - spec.approach, span[1] + spec.approach


def check_coverage(spec, span, where):
    ch = spec.data[0]
    lo, hi = window(spec, span)
    if ch[0] > lo + 1e-9 or ch[-1] < hi - 1e-9:
        raise InputError(where[0], where[1], f"{spec.file} covers chainage {ch[0]:g} to {ch[-1]:g} m; the approach "
                                             f"and span need {lo:g} to {hi:g} m (approach {spec.approach:g} m each side)")


def default_start(spec, direction, span):
    """x of a train's first axle at t = 0: the span end it enters, or `approach` before it."""
    x = span[0] if direction > 0 else span[1]
    return x - direction * (spec.approach if spec is not None else 0.0)


def check_start(spec, start, direction, span, where):
    """A train on an irregular track must start on or behind the approach's far end, on level rail."""
    if spec is None:
        return
    need = default_start(spec, direction, span)
    if direction * (start - need) > 1e-9:
        side = "at or before" if direction > 0 else "at or beyond"
        raise InputError(where[0], where[1], f"on a track with an irregularity the first axle must start {side} x = "
                                             f"{need:g} m (approach {spec.approach:g} m before the span), got "
                                             f"{start:g} m; leave start out to get that")


# ---------------------------------------------------------------- what the time step resolves
STEPS_PER_WAVELENGTH = 20       # steps of travel a wave under the wheels needs (as solver.steps_per_mode's default)


def period_error(scheme, steps):
    """Relative period error of an undamped mode integrated with `steps` steps per period: Newmark
    average acceleration has tan(ω̄ dt/2) = ω dt/2 (longer periods), central difference
    sin(ω̄ dt/2) = ω dt/2 (shorter); a wave passing the wheel at `steps` steps per wavelength is
    forced at that frequency and is integrated with that error."""
    x = math.pi / steps
    return x / (math.atan(x) if scheme == "newmark" else math.asin(min(x, 1.0))) - 1.0


def shortest_wave(spec):
    """(λ, key, text): the shortest wave a spec puts under the wheels, the key that sets it, and
    what it is. A measured file's is twice its closest points' spacing (the shortest wave the
    points can carry)."""
    if spec.model == "harmonic":
        return spec.wavelength, "wavelength", f"the wavelength {spec.wavelength:.4g} m"
    if spec.model in ("fra", "german"):
        return spec.band[0], "band", f"the band's shortest wavelength {spec.band[0]:.4g} m"
    ch = spec.data[0]
    j = int(np.argmin(np.diff(ch)))
    d = float(ch[j + 1] - ch[j])
    return 2.0 * d, "file", (f"the shortest wave {Path(spec.file).name} can carry, {2 * d:.3g} m (twice its closest "
                             f"points' spacing, {d:.3g} m at chainage {ch[j]:.6g} m),")


def _rounded(x, up):
    """x to 3 significant digits, rounded up or down (a limit quoted to the user must hold as printed)."""
    scale = 10.0 ** (2 - math.floor(math.log10(x)))
    return (math.ceil(x * scale) if up else math.floor(x * scale)) / scale


def irregular_specs(scenario):
    """[(spec, key)] of every irregular track and every realisation model's irregularity."""
    specs = [(t.irregularity, f"tracks[{i}].irregularity") for i, t in enumerate(scenario.tracks)
             if getattr(t, "irregularity", None) is not None]
    rs = getattr(scenario, "realisations", None)
    specs += [(m.irregularity, f"realisations.models[{i}].irregularity") for i, m in enumerate(rs.models if rs else [])
              if m.irregularity is not None]
    return specs


def wave_dt(scenario, speed):
    """The longest dt at which the shortest wave of every irregularity spans STEPS_PER_WAVELENGTH
    steps of travel at `speed` (inf on level rails): the automatic dt keeps to it, so an automatic
    dt is never refused by check_resolution."""
    waves = [shortest_wave(spec)[0] for spec, _ in irregular_specs(scenario)]
    return min(waves) / (STEPS_PER_WAVELENGTH * speed) if waves else math.inf


def check_resolution(scenario, speeds, dts):
    """Refuse a track irregularity whose shortest wave the cases' time steps cannot resolve: at the
    case of the longest step of travel v·dt it must span STEPS_PER_WAVELENGTH steps. Every irregular
    track and every realisation model's irregularity is checked against the dts the cases run with."""
    specs = irregular_specs(scenario)
    travel = np.asarray(speeds, float) * np.asarray(dts, float)
    i = int(np.argmax(travel))
    v, dt, step = float(np.asarray(speeds)[i]), float(np.asarray(dts)[i]), float(travel[i])
    N = STEPS_PER_WAVELENGTH
    for spec, key in specs:
        lam, sub, text = shortest_wave(spec)
        if lam >= N * step * (1.0 - 1e-12):        # (wave_dt's own dt passes, whatever its rounding)
            continue
        file, key = spec.where or (scenario.file, key)
        need = _rounded(N * step, up=True)
        fix = {"wavelength": f"use a wavelength of at least {need:g} m",
               "band": f"start the band at {need:g} m or longer",
               "file": f"resample the file to points at least {_rounded(N * step / 2, up=True):g} m apart "
                       "(low-pass filtered)"}[sub]
        scheme = scenario.solver.integrator
        raise InputError(file, f"{key}.{sub}",
                         f"{text} is {lam / step:.3g} steps of travel at {v:.4g} m/s (v·dt = {step:.3g} m, dt = "
                         f"{dt:.3g} s); a wave needs at least {N} (at {N} steps per period the "
                         f"{scheme.replace('_', ' ')} period error is {100 * abs(period_error(scheme, N)):.2g} %): "
                         f"{fix}, or set solver.dt <= {_rounded(lam / (N * v), up=False):g} s")


# ---------------------------------------------------------------- profiles on a grid
@dataclass
class Profile:
    """Mean profile and cross-level on a uniform grid x0 + j h, each row (r, r', r'', r''')."""
    x0: float
    h: float
    mean: np.ndarray               # (4, n)
    cross: np.ndarray              # (4, n)
    description: str = ""

    @functools.cached_property
    def grid(self):
        """The interleaved grid (n, 8): per node the mean profile's r, r', r'', r''', then the cross-level's."""
        return np.ascontiguousarray(np.concatenate([self.mean, self.cross]).T)

    def rail(self, x, side):
        """(r, r', r'') of the rail at x (any shape) on side −1 (near), 0 (centre) or +1 (far)."""
        x = np.asarray(x, float)
        out = np.empty((3, x.size))
        sides = np.ascontiguousarray(np.broadcast_to(np.asarray(side, float), x.shape).ravel())
        _profile_at(np.ascontiguousarray(x.ravel()), sides, self.x0, self.h, self.grid, out)
        return tuple(o.reshape(x.shape) for o in out)


def _smoothstep(xi):
    """C² ramp 0 -> 1 on [0, 1] and its first three derivatives in ξ."""
    xi = np.clip(xi, 0.0, 1.0)
    inside = (xi > 0) & (xi < 1)
    w = xi ** 3 * (10 - 15 * xi + 6 * xi ** 2)
    w1 = 30 * xi ** 2 * (1 - xi) ** 2
    w2 = 60 * xi * (1 - xi) * (1 - 2 * xi)
    w3 = np.where(inside, 60 * (1 - 6 * xi + 6 * xi ** 2), 0.0)
    return w, w1, w2, w3


def _windowed(x, q, lo, hi, taper):
    """q (4, n) times the window (1 inside [lo + taper, hi − taper], ramps to 0 at lo and hi, 0 outside),
    derivatives by Leibniz' rule (worked out on the ramps only)."""
    out = np.where((x >= lo) & (x <= hi), q, 0.0)
    if taper <= 0:
        return out
    binom = ((1,), (1, 1), (1, 2, 1), (1, 3, 3, 1))
    for ramp, sign in (((x >= lo) & (x < lo + taper), 1.0), ((x <= hi) & (x > hi - taper), -1.0)):
        i = np.flatnonzero(ramp)
        w = _smoothstep((x[i] - lo) / taper if sign > 0 else (hi - x[i]) / taper)
        W = [w[k] * (sign / taper) ** k for k in range(4)]         # d^k/dx^k of the ramp
        out[:, i] = [sum(c * W[j] * q[k - j, i] for j, c in enumerate(binom[k])) for k in range(4)]
    return out


def _period(spec, length):
    """2π/ΔΩ of a random spec's sum: the larger of 16 λ_max and the track covered, up to a power of two metres."""
    return 2.0 ** math.ceil(math.log2(max(16.0 * spec.band[1], length)))


def grid_spacing(spec, lo, hi):
    """(h, n, M) of the profile grid on [lo, hi]: spacing h, n nodes, and the inverse FFT's length M
    of a random spec (0 for the others), as the profile builders below make them; n and M as floats
    (they are estimated before anything is allocated: budget)."""
    if spec.model in ("fra", "german"):
        period = _period(spec, hi - lo)
        M = 2.0 ** math.ceil(math.log2(POINTS_PER_WAVELENGTH * period / spec.band[0]))
        h = period / M
    elif spec.model == "harmonic":
        h, M = spec.wavelength / HARMONIC_POINTS, 0.0
    else:
        h, M = min(float(np.min(np.diff(spec.data[0]))) / 4.0, 0.05), 0.0
    return h, math.ceil((hi - lo) / h) + 1.0, M


def profile_bytes(spec, span):
    """(n, kept, peak): the nodes of a spec's profile grid over its window, the bytes a realised
    Profile keeps (mean profile, cross-level and their interleaved grid: 16 floats a node; a random
    spec's spectral components, kept by _components, 3 floats per component, about M / 16 of them)
    and the peak while it is made (the inverse FFT's spectra, output and work arrays, 32 floats per
    FFT point; the window's temporaries, 16 floats a node; a measured spec's spline, 32 floats a
    point of the file).
    Upper bounds of what tracemalloc measures (test_irregularity_input), from the sizes alone:
    nothing is allocated."""
    lo, hi = window(spec, span)
    _, n, M = grid_spacing(spec, lo, hi)
    kept = 128.0 * n + 2.0 * M + 16384.0            # + the objects' own (measured 3-7 kB)
    points = spec.data[0].size if spec.model == "measured" else 0
    return n, kept, kept + 128.0 * n + 256.0 * M + 256.0 * points


def spectral_components(spec, length):
    """(Ω_k, a_mean_k, a_cross_k, period) of a random spec: Ω_k = k ΔΩ in the band, a² / 2 = the
    bin's share of the PSD integral (8-point Gauss–Legendre per bin)."""
    period = _period(spec, length)
    return _components(spec.model, spec.track_class, tuple(spec.band), period) + (period,)


@functools.lru_cache(maxsize=64)
def _components(model, track_class, band, period):
    lam_lo, lam_hi = band
    dW = 2 * math.pi / period
    w_lo, w_hi = 2 * math.pi / lam_hi, 2 * math.pi / lam_lo
    k = np.arange(max(1, math.floor(w_lo / dW)), math.ceil(w_hi / dW) + 1)
    a = np.clip((k - 0.5) * dW, w_lo, w_hi)
    b = np.clip((k + 0.5) * dW, w_lo, w_hi)
    keep = b > a
    k, a, b = k[keep], a[keep], b[keep]
    g, gw = np.polynomial.legendre.leggauss(8)
    w = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * g[None]
    Sv, Sc = fra_psd(w, track_class) if model == "fra" else german_psd(w, track_class)
    half = 0.5 * (b - a)
    Pm = half * ((Sv - Sc / 4.0) @ gw)
    Pc = half * (Sc @ gw)
    return k * dW, np.sqrt(2 * Pm), np.sqrt(2 * Pc)


def random_profile(spec, lo, hi, seed=None):
    """A realisation of a fra / german spec on [lo, hi] (unwindowed), on its grid: one batched
    inverse FFT gives the mean profile and the cross-level with their first three derivatives."""
    omega, am, ac, period = spectral_components(spec, hi - lo)
    rng = np.random.default_rng(spec.seed if seed is None else seed)
    phi_m = rng.uniform(0.0, 2 * math.pi, omega.size)
    phi_c = rng.uniform(0.0, 2 * math.pi, omega.size)
    h, n, M = grid_spacing(spec, lo, hi)
    n, M = int(n), int(M)
    kk = np.rint(omega / (2 * math.pi / period)).astype(int)
    powers = (1j * omega)[None] ** np.arange(4)[:, None]                # d/dx of e^{iΩx}, 0..3 times
    X = np.zeros((8, M // 2 + 1), complex)
    X[:4, kk] = (0.5 * M) * am * np.exp(1j * (phi_m + omega * lo)) * powers      # phases referred to x = 0
    X[4:, kk] = (0.5 * M) * ac * np.exp(1j * (phi_c + omega * lo)) * powers
    rows = scipy.fft.irfft(X, n=M, axis=-1)[:, np.arange(n) % M]        # the sums are periodic
    return lo, h, rows[:4], rows[4:]


def harmonic_profile(spec, lo, hi):
    h, n, _ = grid_spacing(spec, lo, hi)
    n = int(n)
    x = lo + h * np.arange(n)
    W = 2 * math.pi / spec.wavelength
    c, s = np.cos(W * x), np.sin(W * x)
    unit = np.array([c, -W * s, -W ** 2 * c, W ** 3 * s])
    return lo, h, spec.amplitude * unit, spec.cross_level * unit


def measured_profile(spec, lo, hi):
    from scipy.interpolate import CubicSpline
    ch, left, right = spec.data
    mean, cross = 0.5 * (left + right), right - left
    mean = mean - np.polyval(np.polyfit(ch, mean, 1), ch)      # remove the grade
    h, n, _ = grid_spacing(spec, lo, hi)
    x = lo + h * np.arange(int(n))
    rows = []
    for y in (mean, cross):
        sp = CubicSpline(ch, y)
        rows.append(np.array([sp(x, d) for d in range(4)]))
    return lo, h, rows[0], rows[1]


_REALISED = OrderedDict()       # the latest random profiles of this process: a sweep's batches reuse them
KEEP = 256


def realise(spec, span, seed=None):
    """The Profile of a spec over its window (span and approaches), tapered in at both ends. Random
    profiles are kept (the latest 256 of the process): every speed of a realisation rides the same."""
    if spec.model not in ("fra", "german"):
        return _realise(spec, span, seed)
    key = (spec.model, spec.track_class, spec.seed if seed is None else int(seed), tuple(spec.band), spec.approach,
           spec.taper, tuple(span))
    if key not in _REALISED:
        _REALISED[key] = _realise(spec, span, seed)
        while len(_REALISED) > KEEP:
            _REALISED.popitem(last=False)
    return _REALISED[key]


def _realise(spec, span, seed):
    lo, hi = window(spec, span)
    if spec.model in ("fra", "german"):
        x0, h, mean, cross = random_profile(spec, lo, hi, seed)
    elif spec.model == "harmonic":
        x0, h, mean, cross = harmonic_profile(spec, lo, hi)
    else:
        x0, h, mean, cross = measured_profile(spec, lo, hi)
    x = x0 + h * np.arange(mean.shape[1])
    taper = min(spec.taper, 0.5 * (hi - lo))
    return Profile(x0, h, _windowed(x, mean, lo, hi, taper), _windowed(x, cross, lo, hi, taper), spec.describe(seed))


# ---------------------------------------------------------------- under the wheels, every step
# A grid is interleaved, (n, 8): node j holds the mean profile's r, r', r'', r''' and then the
# cross-level's (one cache line), so the interpolation under a wheel reads nodes j and j+1 only.
@njit(cache=True)
def _rail_at(G, x, side, x0, h):
    """(r, r', r'') at x of the rail m + side c/2 from the interleaved grid G (n, 8) of nodes x0 + j h:
    each row by cubic Hermite interpolation between nodes j and j+1 from its values and the next
    row's (its derivative); zero off the grid."""
    u = (x - x0) / h
    j = int(math.floor(u))
    if j < 0 or j >= G.shape[0] - 1:
        return 0.0, 0.0, 0.0
    t = u - j
    t2 = t * t
    t3 = t2 * t
    a0, a1 = 2 * t3 - 3 * t2 + 1, (t3 - 2 * t2 + t) * h
    a2, a3 = -2 * t3 + 3 * t2, (t3 - t2) * h
    g, g1 = G[j], G[j + 1]
    half = 0.5 * side
    r = (a0 * g[0] + a1 * g[1] + a2 * g1[0] + a3 * g1[1]) + half * (a0 * g[4] + a1 * g[5] + a2 * g1[4] + a3 * g1[5])
    r1 = (a0 * g[1] + a1 * g[2] + a2 * g1[1] + a3 * g1[2]) + half * (a0 * g[5] + a1 * g[6] + a2 * g1[5] + a3 * g1[6])
    r2 = (a0 * g[2] + a1 * g[3] + a2 * g1[2] + a3 * g1[3]) + half * (a0 * g[6] + a1 * g[7] + a2 * g1[6] + a3 * g1[7])
    return r, r1, r2


@njit(cache=True)
def _profile_at(x, side, x0, h, G, out):
    """(r, r', r'') at points x of the rail m + side c/2, out (3, n_x); G (n, 8) interleaved."""
    for i in range(x.size):
        out[0, i], out[1, i], out[2, i] = _rail_at(G, x[i], side[i], x0, h)


@njit(cache=True)
def _rails_block(x_start, direction, speeds, n0, dt, pidx, side, x0, h, G, out):
    """r, ṙ = d v r', r̈ = v² r'' under every wheel at the steps n0, n0 + 1, ... of out (B, 3, S, n_w),
    each case at its own speed; the wheel x at step n is the one of contact._positions at t = n dt.
    pidx (S, n_w): profile of each case's wheel (−1: none); G (P, n, 8): the interleaved grids.
    Wheel by wheel, step by step: a wheel's few grid nodes stay in cache over the block."""
    S, nw = pidx.shape
    for s in range(S):
        v = speeds[s]
        for i in range(nw):
            p = pidx[s, i]
            if p < 0:
                out[:, :, s, i] = 0.0
                continue
            Gp, dv, vv = G[p], direction[i] * v, v * v
            for k in range(out.shape[0]):
                r, r1, r2 = _rail_at(Gp, x_start[i] + direction[i] * (v * ((n0 + k) * dt)), side[i], x0[p], h[p])
                out[k, 0, s, i] = r
                out[k, 1, s, i] = dv * r1
                out[k, 2, s, i] = vv * r2


BLOCK_VALUES = 1 << 18          # r, ṙ, r̈ values computed ahead in one block (2 MB); at most BLOCK_STEPS steps
BLOCK_STEPS = 256


class WheelRails:
    """The rail profile under every wheel of a batch of S cases: r, ṙ, r̈ (S, n_w) at step n.

    The wheels move at constant speed, so where they are at every step is known ahead: the values
    are computed for a block of steps at once (one compiled pass over the grids, read in order) and
    handed out step by step. A step's values depend on its own t = n dt only, never on the block,
    so the in-process loop, the ROS bridge node and the composed run, which all call ``at``, get
    the same numbers."""

    def __init__(self, profiles, pidx, side, layout, speeds, descriptions):
        self.profiles = profiles
        self.pidx = np.ascontiguousarray(pidx, np.int64)
        self.side = np.ascontiguousarray(side, float)
        self.layout, self.speeds = layout, np.ascontiguousarray(speeds, float)
        self.descriptions = descriptions           # per case: one line per irregular track
        n = max(p.grid.shape[0] for p in profiles)
        # one array for all; past its own points a profile reads zeros (its window has ended: level rail)
        self._G = np.zeros((len(profiles), n, 8))
        for k, p in enumerate(profiles):
            self._G[k, :p.grid.shape[0]] = p.grid
        self._x0 = np.array([p.x0 for p in profiles])
        self._h = np.array([p.h for p in profiles])
        self._x_start = np.ascontiguousarray(layout.x_start, float)
        self._direction = np.ascontiguousarray(layout.direction, float)
        self._block = None                         # (first step, dt, values (B, 3, S, n_w))
        self.at(0, 0.0)                            # compile / load the kernel now, not in the first step
        self._block = None

    def at(self, n, dt):
        """(r, ṙ, r̈) under every wheel at step n, (3, S, n_w), from the block of steps holding n."""
        b = self._block
        if b is None or b[1] != dt or not 0 <= n - b[0] < b[2].shape[0]:
            S, nw = self.pidx.shape
            out = np.empty((max(1, min(BLOCK_STEPS, BLOCK_VALUES // max(1, 3 * S * nw))), 3, S, nw))
            _rails_block(self._x_start, self._direction, self.speeds, n, dt, self.pidx, self.side, self._x0,
                         self._h, self._G, out)
            self._block = b = (n, dt, out)
        return b[2][n - b[0]]

    def copy(self):
        """An independent copy (a component drops finished cases from its own)."""
        return self.subset(np.arange(self.speeds.size))

    def subset(self, rows):
        rows = np.atleast_1d(rows)
        return WheelRails(self.profiles, self.pidx[rows], self.side, self.layout, self.speeds[rows],
                          [self.descriptions[r] for r in rows])

    def keep(self, mask):
        """Go on with only the cases in `mask` (as the components do)."""
        self.pidx = np.ascontiguousarray(self.pidx[mask])
        self.speeds = np.ascontiguousarray(self.speeds[mask])
        self.descriptions = [d for d, k in zip(self.descriptions, mask) if k]
        if self._block is not None:
            self._block = self._block[:2] + (np.ascontiguousarray(self._block[2][:, :, mask]),)


def wheel_sides(scenario, layout):
    """(track index, side) of every wheel: side −1 near rail, +1 far rail, 0 the track centreline."""
    track_of_vehicle = []
    names = [t.name for t in scenario.tracks]
    for traffic in scenario.traffic:
        track_of_vehicle += [names.index(traffic.track)] * len(traffic.train.vehicles)
    track = np.asarray(track_of_vehicle, int)[layout.vehicle]
    offset = np.array([scenario.tracks[t].offset for t in track])
    half = np.array([scenario.tracks[t].rail_spacing / 2 for t in track])
    return track, np.rint((layout.lateral - offset) / half)


def wheel_rails(scenario, layout, speeds, span, seeds=None):
    """WheelRails of a scenario's tracks for cases at `speeds`, or None if no track is irregular.
    `seeds` (one per case, optional) replaces every random track's seed by that case's: seeds[s] on
    the first random track, seeds[s] + 1 on the second, ... (realisations)."""
    specs = [getattr(t, "irregularity", None) for t in scenario.tracks]
    if all(s is None for s in specs):
        return None
    speeds = np.atleast_1d(np.asarray(speeds, float))
    S = speeds.size
    track, side = wheel_sides(scenario, layout)
    cache = {}
    per_case = np.full((S, len(specs)), -1, int)
    for s in range(S):
        n_random = 0
        for t, spec in enumerate(specs):
            if spec is None:
                continue
            seed = None
            if spec.model in ("fra", "german"):
                seed = spec.seed if seeds is None else int(seeds[s]) + n_random
                n_random += 1
            per_case[s, t] = cache.setdefault((t, seed), len(cache))
    from .budget import check_profiles
    check_profiles(scenario, [(t, specs[t]) for t, _ in cache], span)       # before any grid is allocated
    profiles = [realise(specs[t], span, seed) for t, seed in cache]
    descriptions = [[f"{scenario.tracks[t].name}: {profiles[per_case[s, t]].description}"
                     for t in range(len(specs)) if specs[t] is not None] for s in range(S)]
    pidx = per_case[:, track]
    return WheelRails(profiles, pidx, side, layout, speeds, ["; ".join(d) for d in descriptions])
