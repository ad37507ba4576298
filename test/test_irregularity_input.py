"""Bad track-irregularity input through the CLI: exit code 2 and one line `error: FILE: KEY: PROBLEM`
(the helpers of test_bad_input.py). Realisations of zero or less are the probabilistic sweep's."""
import math

import numpy as np
import pytest

from test_bad_input import assert_one_line, make_tree, run_inprocess

KEY = "tracks[0].irregularity"
FRA = {"model": "fra", "class": 4, "seed": 1}


def with_irregularity(irr):
    def mutate(d):
        d["tracks"][0]["irregularity"] = irr
    return mutate


CASES = [
    ("unknown-psd", {"model": "iso_8608", "class": 4}, f"{KEY}.model", ["must be one of", "fra", "german", "iso_8608"]),
    ("unknown-fra-class", {**FRA, "class": 7}, f"{KEY}.class", ["unknown fra track class", "7", "1, 2, 3, 4, 5, 6"]),
    ("fra-class-as-text", {**FRA, "class": "four"}, f"{KEY}.class", ["unknown fra track class", "four"]),
    ("unknown-german-level", {"model": "german", "class": "medium"}, f"{KEY}.class", ["unknown german", "low, high"]),
    ("band-reversed", {**FRA, "band": ["100 m", "1 m"]}, f"{KEY}.band", ["shortest wavelength", "100", "below"]),
    ("band-equal", {**FRA, "band": ["10 m", "10 m"]}, f"{KEY}.band", ["shortest wavelength", "below"]),
    ("band-one-value", {**FRA, "band": ["10 m"]}, f"{KEY}.band", ["two wavelengths"]),
    ("band-not-length", {**FRA, "band": ["1 s", "100 s"]}, f"{KEY}.band[0]", ["not a length"]),
    ("seed-float", {**FRA, "seed": 1.5}, f"{KEY}.seed", ["whole number", "1.5"]),
    ("seed-text", {**FRA, "seed": "abc"}, f"{KEY}.seed", ["whole number", "abc"]),
    ("seed-bool", {**FRA, "seed": True}, f"{KEY}.seed", ["whole number", "true"]),
    ("seed-negative", {**FRA, "seed": -3}, f"{KEY}.seed", ["must not be negative"]),
    ("taper-over-approach", {**FRA, "approach": "10 m", "taper": "20 m"}, f"{KEY}.taper", ["longer than the approach"]),
    ("unknown-key", {**FRA, "amplitude": "5 mm"}, f"{KEY}.amplitude", ["unknown key"]),
    ("harmonic-no-wavelength", {"model": "harmonic", "amplitude": "5 mm"}, f"{KEY}.wavelength", ["missing key"]),
]


@pytest.mark.parametrize("name,irr,key,words", CASES, ids=[c[0] for c in CASES])
def test_bad_irregularity(tmp_path, capsys, name, irr, key, words):
    paths = make_tree(tmp_path, scenario=with_irregularity(irr))
    rc, err = run_inprocess(["modes", paths["scenarios"]], capsys)
    assert_one_line(rc, err, paths["scenarios"], key, *words)


def test_train_starting_inside_the_approach(tmp_path, capsys):
    def mutate(d):
        d["tracks"][0]["irregularity"] = FRA
        d["trains"][0]["start"] = "0 ft"
    paths = make_tree(tmp_path, scenario=mutate)
    rc, err = run_inprocess(["modes", paths["scenarios"]], capsys)
    assert_one_line(rc, err, paths["scenarios"], "trains[0].start", "at or before x = -100 m", "leave start out")


# ---------------------------------------------------------------- measured profiles
GOOD = "chainage [ft],left [in],right [in]\n" + "".join(f"{x},{0.1 * (x % 7)},{0.05 * (x % 5)}\n"
                                                          for x in range(-400, 501, 5))


def measured(tmp_path, text, approach="100 m"):
    (tmp_path / "profile.csv").write_text(text)
    csv_path = tmp_path / "profile.csv"
    return csv_path, with_irregularity({"model": "measured", "file": str(csv_path), "approach": approach})


def test_measured_profile_is_read(tmp_path):
    """A good file loads: ft and in converted, the grade removed, the cross-level kept."""
    from bridge_sim import coupling
    from bridge_sim.config import load_scenario
    csv_path, mutate = measured(tmp_path, GOOD)
    paths = make_tree(tmp_path, scenario=mutate)
    s = load_scenario(paths["scenarios"])
    ch, left, right = s.tracks[0].irregularity.data
    assert ch[0] == pytest.approx(-400 * 0.3048) and left[2] == pytest.approx(0.1 * (-390 % 7) * 0.0254)
    case = coupling.setup(s, [20.0])
    assert "measured" in case.rails.descriptions[0]
    prof = case.rails.profiles[0]
    x = 10 * 0.3048                                       # a data point on the span, past the tapers
    want_cross = (0.05 * (10 % 5) - 0.1 * (10 % 7)) * 0.0254
    assert prof.rail(x, 1.0)[0] - prof.rail(x, -1.0)[0] == pytest.approx(want_cross, abs=1e-12)


BAD_FILES = [
    ("no-rows", "chainage [m],left [mm],right [mm]\n", "line 2", ["no rows"]),
    ("one-row", "chainage [m],left [mm],right [mm]\n0,1,1\n", "line 3", ["only one row"]),
    ("empty-file", "", "line 1", ["no header"]),
    ("non-monotone", "chainage [m],left [mm],right [mm]\n-200,0,0\n0,1,1\n-10,2,2\n300,0,0\n", "line 4",
     ["chainage -10 m after 0 m", "monotonically"]),
    ("repeated-chainage", "chainage [m],left [mm],right [mm]\n-200,0,0\n0,1,1\n0,2,2\n300,0,0\n", "line 4",
     ["monotonically"]),
    ("nan", "chainage [m],left [mm],right [mm]\n-200,0,0\n0,nan,1\n300,0,0\n", "line 3", ["nan"]),
    ("not-a-number", "chainage [m],left [mm],right [mm]\n-200,0,0\n0,x,1\n300,0,0\n", "line 3", ["not a number"]),
    ("wrong-units", "chainage [m],left [kg],right [mm]\n-200,0,0\n300,0,0\n", "line 1, column 'left [kg]'",
     ["not a length"]),
    ("no-units", "chainage [m],left,right [mm]\n-200,0,0\n300,0,0\n", "line 1", ["gives no unit", "left"]),
    ("wrong-columns", "x [m],left [mm],right [mm]\n-200,0,0\n300,0,0\n", "line 1", ["chainage [unit]"]),
    ("short-row", "chainage [m],left [mm],right [mm]\n-200,0,0\n300,0\n", "line 3", ["expected 3 values"]),
]


@pytest.mark.parametrize("name,text,key,words", BAD_FILES, ids=[c[0] for c in BAD_FILES])
def test_bad_measured_file(tmp_path, capsys, name, text, key, words):
    csv_path, mutate = measured(tmp_path, text)
    paths = make_tree(tmp_path, scenario=mutate)
    rc, err = run_inprocess(["modes", paths["scenarios"]], capsys)
    assert_one_line(rc, err, csv_path, key, *words)


def test_measured_file_not_covering_approach_and_span(tmp_path, capsys):
    """The span is 0–100 ft (30.48 m); with a 100 m approach the file must cover −100 to 130.48 m."""
    text = "chainage [m],left [mm],right [mm]\n-50,0,0\n0,1,1\n140,0,0\n"
    csv_path, mutate = measured(tmp_path, text)
    paths = make_tree(tmp_path, scenario=mutate)
    rc, err = run_inprocess(["modes", paths["scenarios"]], capsys)
    assert_one_line(rc, err, paths["scenarios"], f"{KEY}.file", "covers chainage -50 to 140 m",
                    "need -100 to 130.48 m")


def test_measured_file_missing(tmp_path, capsys):
    paths = make_tree(tmp_path, scenario=with_irregularity({"model": "measured", "file": "nowhere.csv"}))
    rc, err = run_inprocess(["modes", paths["scenarios"]], capsys)
    assert_one_line(rc, err, paths["scenarios"], f"{KEY}.file", "no measured profile 'nowhere.csv'")


# ---------------------------------------------------------------- what the time step resolves
# Every wave under the wheels must span irregularity.STEPS_PER_WAVELENGTH = 20 steps of travel v·dt
# at the dt its case runs with (on 03d72bb a 5 cm harmonic or an FRA band down to 1 cm ran, aliased,
# and 1 µm ones died in a MemoryError).


USER_DT = "1.16854 ms"      # test_warren's automatic dt at 60 mph on level rails, given as the user's


def with_irregularity_at_user_dt(irr, dt=USER_DT):
    """The irregularity, with a solver.dt of the user's: an automatic dt adapts to the shortest wave."""
    def mutate(d):
        d["tracks"][0]["irregularity"] = irr
        d["solver"] = {"dt": dt}
    return mutate


def _with_dense_pair(gap):
    """GOOD with one more point `gap` (m) after chainage 0."""
    rows = GOOD.splitlines()
    i = rows.index("0,0.0,0.0")
    return "\n".join(rows[:i + 1] + [f"{gap / 0.3048!r},0.0,0.0"] + rows[i + 1:]) + "\n"


UNRESOLVED = [
    ("harmonic-5-cm", {"model": "harmonic", "amplitude": "1 mm", "wavelength": "5 cm"}, "wavelength",
     ["the wavelength 0.05 m is 1.6 steps of travel", "use a wavelength of at least 0.627 m",
      "solver.dt <= 9.32e-05 s"]),
    ("harmonic-1-um", {"model": "harmonic", "amplitude": "1 mm", "wavelength": "1 um"}, "wavelength",
     ["the wavelength 1e-06 m is 3.19e-05 steps"]),
    ("fra-band-1-cm", {**FRA, "band": ["1 cm", "100 m"]}, "band",
     ["shortest wavelength 0.01 m is 0.319 steps", "start the band at 0.627 m or longer"]),
    ("fra-band-1-um", {**FRA, "band": ["1 um", "100 m"]}, "band", ["shortest wavelength 1e-06 m"]),
    ("german-band-10-cm", {"model": "german", "class": "low", "band": ["10 cm", "100 m"]}, "band",
     ["0.1 m is 3.19 steps"]),
]


@pytest.mark.parametrize("name,irr,sub,words", UNRESOLVED, ids=[c[0] for c in UNRESOLVED])
def test_a_wave_the_time_step_cannot_resolve_is_refused(tmp_path, capsys, name, irr, sub, words):
    """test_warren at 60 mph, dt 1.17 ms: v·dt = 3.13 cm, so a wave needs 0.627 m (20 × 0.03134 m, up)."""
    paths = make_tree(tmp_path, scenario=with_irregularity_at_user_dt(irr))
    rc, err = run_inprocess(["run", paths["scenarios"], "--speed", "60 mph", "--out", tmp_path / "out"], capsys)
    assert_one_line(rc, err, paths["scenarios"], f"{KEY}.{sub}", *words, "at 26.82 m/s", "v·dt = 0.0313 m",
                    "needs at least 20", "newmark period error is 0.82 %")
    assert not (tmp_path / "out" / "impact.csv").exists()


@pytest.mark.parametrize("gap,words", [(1e-6, ["can carry, 2e-06 m", "spacing, 1e-06 m at chainage 0 m"]),
                                       (0.1, ["can carry, 0.2 m", "spacing, 0.1 m at chainage 0 m", "6.38 steps"])])
def test_measured_points_closer_than_the_time_step_resolves_are_refused(tmp_path, capsys, gap, words):
    """Points Δ apart carry waves down to 2Δ, which must span 20 steps: Δ >= 0.3134 m here."""
    csv_path, mutate = measured(tmp_path, _with_dense_pair(gap))

    def at_user_dt(d):
        mutate(d)
        d["solver"] = {"dt": USER_DT}
    paths = make_tree(tmp_path, scenario=at_user_dt)
    rc, err = run_inprocess(["run", paths["scenarios"], "--speed", "60 mph", "--out", tmp_path / "out"], capsys)
    assert_one_line(rc, err, paths["scenarios"], f"{KEY}.file", *words, "profile.csv",
                    "resample the file to points at least 0.314 m apart")


def test_a_realisation_models_band_is_checked_too(tmp_path, capsys):
    def mutate(d):
        d["tracks"][0]["irregularity"] = FRA
        d["realisations"] = {"count": 2, "seed": 1, "models": [{"name": "fine", "irregularity": {**FRA, "band": ["1 cm", "100 m"]}}]}
        d["solver"] = {"dt": USER_DT}
    paths = make_tree(tmp_path, scenario=mutate)
    rc, err = run_inprocess(["sweep", paths["scenarios"], "--quiet", "--workers", "1", "--out", tmp_path / "out"], capsys)
    assert_one_line(rc, err, paths["scenarios"], "realisations.models[0].irregularity.band", "0.319 steps of travel")


def test_the_check_uses_the_dt_each_case_runs_with(tmp_path):
    """The limit is 20 v·dt at the case of the largest v·dt, with the dt the cases then run with:
    a wavelength just above it runs (and its case has that dt), just below it is refused; the dt
    the refusal suggests is accepted."""
    from bridge_sim import coupling, irregularity
    from bridge_sim.config import load_scenario
    from bridge_sim.errors import InputError
    assert irregularity.STEPS_PER_WAVELENGTH == 20
    level = load_scenario(make_tree(tmp_path / "level")["scenarios"])
    step = float(max(v * dt for v, dt in zip(level.speeds, coupling.case_dts(level))))      # 60 mph, auto dt
    assert step == pytest.approx(26.8224 * 1.16854e-3, rel=1e-5)

    def scenario(lam, where, solver=None):
        def mutate(d):
            d["tracks"][0]["irregularity"] = {"model": "harmonic", "amplitude": "1 mm", "wavelength": f"{lam!r} m",
                                              "approach": "20 m", "taper": "5 m"}
            if solver:
                d["solver"] = solver
        return load_scenario(make_tree(tmp_path / where, scenario=mutate)["scenarios"])
    user = {"dt": f"{step / 26.8224!r} s"}                         # the automatic dt of 60 mph, as the user's
    ok = scenario(20 * step * (1 + 1e-9), "above", solver=user)
    groups = coupling.setups(ok)
    assert [g.dt for _, g in groups] == [step / 26.8224]
    with pytest.raises(InputError) as e:
        coupling.setups(scenario(20 * step * (1 - 1e-9), "below", solver=user))
    assert "26.82 m/s" in str(e.value) and "needs at least 20" in str(e.value)
    # 40 mph alone needs less: 20 × 17.88 m/s × dt
    below = scenario(20 * step * (1 - 1e-9), "slow", solver=user)
    coupling.setups(below, speeds=[17.8816])
    suggested = float(str(e.value).split("solver.dt <= ")[1].split(" s")[0])
    coupling.setups(scenario(20 * step * (1 - 1e-9), "fixed", solver={"dt": f"{suggested!r} s"}))


def test_an_automatic_dt_adapts_to_the_shortest_wave(tmp_path, capsys):
    """With no solver.dt the time step is the program's to choose: it shortens to 20 steps of travel
    per shortest wave (irregularity.wave_dt) where the bridge's own dt is longer, and keeps the
    bridge's where it is shorter (a long wave changes nothing, to the bit); a wave so short that its
    dt makes the run too long is refused by the step budget, naming the irregularity's key."""
    from bridge_sim import coupling
    from bridge_sim.config import load_scenario
    level = load_scenario(make_tree(tmp_path / "level")["scenarios"])
    level_dts = coupling.case_dts(level)

    def scenario(where, irr):
        return load_scenario(make_tree(tmp_path / where, scenario=with_irregularity(irr))["scenarios"])
    harmonic = {"model": "harmonic", "amplitude": "1 mm", "wavelength": "0.3 m", "approach": "20 m", "taper": "5 m"}
    short = scenario("short", harmonic)
    dts = coupling.case_dts(short)
    expect = np.minimum(level_dts, 0.3 / (20 * np.asarray(short.speeds)))
    assert np.array_equal(dts, expect)
    assert np.any(dts < level_dts)                                        # the wave governs at 60 mph at least
    assert all(len(g.n_steps) for _, g in coupling.setups(short))          # accepted: no refusal
    long_wave = scenario("long", {**harmonic, "wavelength": "30 m"})
    assert np.array_equal(coupling.case_dts(long_wave), level_dts)
    paths = make_tree(tmp_path / "tiny", scenario=with_irregularity({**FRA, "band": ["1 cm", "100 m"]}))
    rc, err = run_inprocess(["run", paths["scenarios"], "--speed", "60 mph", "--max-steps", "1e5",
                             "--out", tmp_path / "out"], capsys)
    assert_one_line(rc, err, paths["scenarios"], f"{KEY}.band (its shortest wave sets the automatic dt)", "1e+05")


@pytest.mark.parametrize("scheme,expected", [("newmark", 0.0082), ("central_difference", -0.0041)])
def test_the_period_error_quoted_is_the_integrators(scheme, expected):
    """The period error the refusal quotes for 20 steps per period (0.82 % Newmark, -0.41 % central
    difference) is what the project's integrators give: one undamped DOF, 20 steps per period,
    the period measured over 100 periods from the zero crossings."""
    from bridge_sim import integrators, irregularity
    N, w = 20, 2 * math.pi
    integ = integrators.make(scheme, np.eye(1), np.zeros((1, 1)), np.array([[w * w]]), 1.0 / N)
    zero = np.zeros((1, 1))
    state = integ.start(np.ones((1, 1)), zero, zero)
    d = [1.0]
    for _ in range(100 * N + 40):
        integ.step(state, zero)
        d.append(float(state[0][0, 0]))
    d = np.array(d)
    i = np.nonzero((d[:-1] > 0) & (d[1:] <= 0))[0]                  # downward zero crossings
    t = (i + d[i] / (d[i] - d[i + 1])) / N                          # linear interpolation
    period = (t[100] - t[0]) / 100
    assert period - 1 == pytest.approx(irregularity.period_error(scheme, N), abs=2e-4)
    assert irregularity.period_error(scheme, N) == pytest.approx(expected, abs=5e-5)


# ---------------------------------------------------------------- the profile grid, under the memory budget
# A wave the time step resolves can still need a grid that does not fit: estimated from its size
# (irregularity.profile_bytes) and refused before it is allocated, like the other sizes (budget.py).
GRIDS = [
    ("harmonic-0.1-mm", {"model": "harmonic", "amplitude": "1 mm", "wavelength": "0.1 mm"}, "wavelength",
     ["1.48e+08 points", "spacing 1.56e-06 m, the wavelength / 64", "use a longer wavelength"]),
    ("fra-band-1-mm", {**FRA, "band": ["1 mm", "100 m"]}, "band",
     ["3.78e+06 points", "the band's shortest wavelength / 16 or finer", "raise the band's shortest wavelength"]),
]


def _run_rss(argv, capsys):
    import resource
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    rc, err = run_inprocess(argv, capsys)
    return rc, err, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before


@pytest.mark.parametrize("name,irr,sub,words", GRIDS, ids=[c[0] for c in GRIDS])
def test_a_profile_grid_beyond_the_memory_budget_is_refused_before_it_is_made(tmp_path, capsys, name, irr, sub, words):
    """At dt = 0.1 µs (v·dt = 2.7 µm at 60 mph) a 0.1 mm wave and a band down to 1 mm are resolved,
    but their grids need 48 GB and 9 GB; under --max-memory 1 GB they are refused naming the key."""
    def mutate(d):
        d["tracks"][0]["irregularity"] = irr
        d["solver"] = {"dt": "0.1 us"}
    paths = make_tree(tmp_path, scenario=mutate)
    rc, err, grown = _run_rss(["run", paths["scenarios"], "--speed", "60 mph", "--max-memory", "1 GB",
                               "--out", tmp_path / "out"], capsys)
    assert_one_line(rc, err, paths["scenarios"], f"{KEY}.{sub}", "the profile grid needs", *words,
                    "over the 230.5 m of span and approaches", "above --max-memory 0.931 gb", "raise --max-memory")
    assert grown < 100 * 1024                        # kB: refused before anything was allocated


def test_measured_points_too_close_for_the_memory_budget(tmp_path, capsys):
    """Points 0.1 mm apart: resolved at dt = 0.1 µs, but a grid of a quarter of that, 9.2e6 points."""
    csv_path, mutate = measured(tmp_path, _with_dense_pair(1e-4))

    def with_dt(d):
        mutate(d)
        d["solver"] = {"dt": "0.1 us"}
    paths = make_tree(tmp_path, scenario=with_dt)
    rc, err, grown = _run_rss(["run", paths["scenarios"], "--speed", "60 mph", "--max-memory", "1 GB",
                               "--out", tmp_path / "out"], capsys)
    assert_one_line(rc, err, paths["scenarios"], f"{KEY}.file", "9.22e+06 points",
                    "a quarter of the file's closest points' spacing", "thin out the file's closest points")
    assert grown < 100 * 1024


def test_a_batch_of_realisations_is_refused_when_its_profiles_do_not_fit(tmp_path):
    """Each case of a realisation batch has its own profile: 64 of them (3689 nodes each) are counted
    together before any is made, and the refusal names --batch."""
    from bridge_sim import coupling, irregularity
    from bridge_sim.config import load_scenario
    from bridge_sim.errors import InputError
    sc = load_scenario(make_tree(tmp_path, scenario=with_irregularity(FRA))["scenarios"])
    one = irregularity.profile_bytes(sc.tracks[0].irregularity, (0.0, 30.48))
    assert one[0] == 3689
    need = 64 * (one[1] + 64 * one[0]) + one[2] - one[1]
    sc.solver.max_memory = need * 0.99
    irregularity._REALISED.clear()
    with pytest.raises(InputError) as e:
        coupling.setups(sc, speeds=[26.8224] * 64, seeds=range(1000, 1064))
    assert "tracks[0].irregularity.band" in str(e.value) and "(64 profiles)" in str(e.value)
    assert "use a smaller --batch" in str(e.value)
    assert not any(k[2] >= 1000 for k in irregularity._REALISED)            # none was made
    sc.solver.max_memory = need * 1.01
    assert len(coupling.setups(sc, speeds=[26.8224] * 64, seeds=range(1000, 1064))[0][1].rails.profiles) == 64


def test_profile_bytes_bound_what_making_a_profile_allocates():
    """irregularity.profile_bytes against tracemalloc while _realise makes the profile and its grid:
    the peak and what is kept are at most the estimate, and the peak estimate at most 4 × the peak."""
    import gc
    import tracemalloc
    from bridge_sim import irregularity
    from bridge_sim.irregularity import IrregularitySpec
    ch = np.arange(-150.0, 200.0, 0.1)
    specs = [IrregularitySpec("fra", track_class=4, seed=3, band=(0.05, 100.0)),
             IrregularitySpec("fra", track_class=4, seed=3, band=(0.5, 3000.0)),
             IrregularitySpec("german", track_class="low", seed=3, band=(1.0, 100.0), approach=1000.0),
             IrregularitySpec("harmonic", amplitude=0.001, wavelength=0.05),
             IrregularitySpec("measured", data=(ch, 1e-3 * np.sin(ch), 1e-3 * np.cos(ch)), file="p.csv")]
    span = (0.0, 30.48)
    for spec in specs[2:]:                               # imports and compilation outside the measurement
        irregularity._realise(spec, span, None).grid
    for spec in specs:
        n, kept, peak = irregularity.profile_bytes(spec, span)
        irregularity._components.cache_clear()
        gc.collect()
        tracemalloc.start()
        profile = irregularity._realise(spec, span, None)
        profile.grid
        held, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        assert profile.grid.shape[0] == n
        assert held <= kept and top <= peak <= 4 * top, (spec.model, spec.band, held, kept, top, peak)


def test_the_tail_a_cut_band_would_drop_carries_the_wheels_forcing():
    """docs/scenarios.md, why an unresolved band is refused and not cut: for FRA class 4 over
    1 cm-100 m, the part below 0.627 m (60 mph, dt 1.17 ms) holds 0.0016 % of the profile's
    variance but 98.6 % of its curvature's (∫ Ω⁴ S_v dΩ), so a "variance dropped" would mislead."""
    from scipy import integrate
    from bridge_sim.irregularity import fra_psd

    def var(shortest, power):
        return integrate.quad(lambda w: fra_psd(w, 4)[0] * w ** power, 2 * math.pi / 100.0, 2 * math.pi / shortest,
                              limit=500)[0]
    dropped = {p: 1 - var(0.627, p) / var(0.01, p) for p in (0, 4)}
    assert dropped[0] == pytest.approx(1.6e-5, rel=0.05) and dropped[4] == pytest.approx(0.986, abs=0.001)
