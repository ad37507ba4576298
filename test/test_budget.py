"""Bounded work (budget.py): a run too long or too large is refused before anything is allocated,
with the estimate and the key to change; the limits are the user's to raise."""
import math
import resource
from pathlib import Path

import numpy as np
import pytest
import yaml

from bridge_sim import analysis, budget, coupling
from bridge_sim.cli import main
from bridge_sim.config import load_scenario
from bridge_sim.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
WARREN = ROOT / "config" / "scenarios" / "test_warren.yaml"


def scenario(tmp_path, scenario_extra=None, gap="8 ft", speeds=("40 mph",)):
    tr = yaml.safe_load((ROOT / "config" / "trains" / "test_two_cars.yaml").read_text())
    tr["consist"][0]["gap_after"] = gap
    (tmp_path / "train.yaml").write_text(yaml.safe_dump(tr))
    data = yaml.safe_load(WARREN.read_text())
    data["bridge"] = str(ROOT / "config" / "bridges" / "test_warren.yaml")
    data["trains"][0]["train"] = str(tmp_path / "train.yaml")
    data["speeds"] = list(speeds)
    data.update(scenario_extra or {})
    # the plausibility ranges (config) would refuse these inputs first: lift them, the budget still holds
    data.setdefault("solver", {})["allow_extreme"] = True
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("extra, gap, key", [
    ({"solver": {"dt": "1e-12 s"}}, "8 ft", "solver.dt"),
    ({"solver": {"extra_time": "1e9 s"}}, "8 ft", "solver.extra_time"),
    ({}, "1e9 m", "trains"),
    ({"speeds": ["1e-6 mph"]}, "8 ft", "speeds"),
])
def test_too_many_steps_refused_with_the_key(tmp_path, extra, gap, key):
    path = scenario(tmp_path, extra, gap)
    sc = load_scenario(path)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(InputError) as e:
        analysis.simulate(sc)
    msg = str(e.value)
    assert f": {key}" in msg and "--max-steps" in msg and "\n" not in msg, msg
    assert "integration steps" in msg
    # refused before allocating: the peak RSS did not grow by 100 MB
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 100 * 1024


def test_steps_per_mode_is_capped_naming_the_key(tmp_path):
    """steps_per_mode 1e9 is refused by its hard cap (not lifted by allow_extreme), naming the key."""
    with pytest.raises(InputError, match="solver.steps_per_mode"):
        load_scenario(scenario(tmp_path, {"solver": {"steps_per_mode": 1000000000}}))


def test_speed_range_step_refused(tmp_path):
    path = scenario(tmp_path, {"speeds": {"from": "20 mph", "to": "80 mph", "step": "1e-6 mph", "unit": "mph"}})
    with pytest.raises(InputError, match="speeds.step"):
        load_scenario(path)


def test_limits_can_be_raised(tmp_path, capsys):
    """--max-steps below the case's steps refuses it, naming the estimate; the default runs it."""
    path = scenario(tmp_path)
    sc = load_scenario(path)
    n = int(coupling.setup(sc).n_steps[0])
    rc = main(["run", str(path), "--out", str(tmp_path / "a"), "--max-steps", str(n - 1)])
    err = capsys.readouterr().err
    assert rc == 2 and f"{float(n):.3g} integration steps" in err and "raise --max-steps" in err
    assert not (tmp_path / "a" / "impact.csv").exists()
    assert main(["run", str(path), "--out", str(tmp_path / "b"), "--max-steps", str(n)]) == 0
    capsys.readouterr()


def test_memory_estimate_bounds_the_recorder(tmp_path, capsys):
    """The estimate covers what the recorder holds (histories of the outputs asked for), and
    --max-memory below it refuses the run, naming outputs.history."""
    path = scenario(tmp_path, {"outputs": {"members": "all", "joints": "all", "history": True, "vehicle_history": True}})
    sc = load_scenario(path)
    groups = coupling.setups(sc)
    case = groups[0][1]
    sel = analysis.selection(case.model, sc)
    est = analysis.check_budget(sc, groups, sel)
    rec = coupling.Recorder(case.model, 1, int(case.n_steps.max()), sel[0], sel[1], True, case.fleet, True)
    held = rec.t.nbytes + rec.joint.nbytes + rec.member.nbytes + rec.body.nbytes + rec.contact.nbytes
    assert held <= est.history_bytes <= 3 * held
    rc = main(["run", str(path), "--out", str(tmp_path / "m"), "--max-memory", f"{held / 2**20 / 2:.3f} MiB"])
    err = capsys.readouterr().err
    assert rc == 2 and "outputs.history" in err and "--max-memory" in err and err.count("\n") == 1, err
    rc = main(["run", str(path), "--out", str(tmp_path / "m"), "--max-memory", "lots"])
    assert rc == 2 and "--max-memory" in capsys.readouterr().err


def test_format_xml_is_one_line(tmp_path, capsys):
    rc = main(["sweep", str(WARREN), "--out", str(tmp_path / "x"), "--format", "xml", "--quiet"])
    out = capsys.readouterr()
    assert rc == 2 and out.err.count("\n") == 1 and "--format" in out.err and "xml" in out.err
    assert "usage" not in out.err


# ---------------------------------------------------------------- realisations
# A realisations sweep runs speeds × initial conditions × realisations × models cases (montecarlo.run):
# the budget counts them without listing them (on 03d72bb it counted one realisation, so a count of
# 10⁹ hung listing its seeds, and the estimate ignored the realisations' profiles and results).
FRA4 = {"model": "fra", "class": 4, "seed": 1, "approach": "20 m", "taper": "5 m"}


class Started(Exception):
    """montecarlo.run was reached: the budget let the sweep start."""


@pytest.fixture
def no_run(monkeypatch):
    from bridge_sim import montecarlo

    def run(*args, **kwargs):
        raise Started()
    monkeypatch.setattr(montecarlo, "run", run)


def realisations_scenario(tmp_path, realisations, speeds=("40 mph", "60 mph")):
    data = yaml.safe_load(WARREN.read_text())
    data["tracks"][0]["irregularity"] = dict(FRA4)
    return scenario(tmp_path, {"tracks": data["tracks"], "realisations": realisations}, speeds=speeds)


def steps_of(path):
    """Σ n_steps over speeds × initial conditions: the steps of one realisation, from coupling.setups."""
    sc = load_scenario(path)
    return sum(float(case.n_steps.sum()) for _, case in coupling.setups(sc)) * len(sc.initial_conditions)


def sweep(path, tmp_path, capsys, *extra):
    rc = main(["sweep", str(path), "--out", str(tmp_path / "out"), "--quiet", "--workers", "1", *map(str, extra)])
    return rc, capsys.readouterr().err


def test_a_billion_realisations_are_refused_by_the_step_budget(tmp_path, capsys, no_run):
    path = realisations_scenario(tmp_path, {"count": 1000000000, "seed": 1})
    one = steps_of(path)
    rc, err = sweep(path, tmp_path, capsys)
    assert rc == 2 and err.count("\n") == 1, err
    assert f"error: {path}: realisations.count: the sweep needs {1e9 * one:.3g} integration steps" in err
    assert "2 speed(s) × 2 initial condition(s) × 1000000000 realisation(s) × 1 model(s) = 4e+09 cases" in err
    assert "change realisations.count or raise --max-steps" in err
    # the same through --realisations names the option
    (tmp_path / "b").mkdir()
    path = realisations_scenario(tmp_path / "b", {"count": 2, "seed": 1})
    rc, err = sweep(path, tmp_path, capsys, "--realisations", 1000000000)
    assert rc == 2 and err.startswith("error: --realisations: realisations: the sweep needs") and err.count("\n") == 1


def test_the_step_budget_counts_every_realisation(tmp_path, capsys, no_run):
    """count × Σ n_steps: --max-steps one below it is refused naming realisations.count, at it the
    sweep starts."""
    path = realisations_scenario(tmp_path, {"count": 7, "seed": 1, "round": 3})
    total = 7 * steps_of(path)
    rc, err = sweep(path, tmp_path, capsys, "--max-steps", total - 1)
    assert rc == 2 and f": realisations.count: the sweep needs {total:.3g} integration steps" in err, err
    assert "= 28 cases" in err
    with pytest.raises(Started):
        sweep(path, tmp_path, capsys, "--max-steps", total)


def test_the_memory_budget_counts_the_results_kept(tmp_path, capsys, no_run):
    """Ten million realisations within the steps (raised) keep 4e7 results (16 kB each here):
    refused on memory, naming realisations.count."""
    path = realisations_scenario(tmp_path, {"count": 10000000, "seed": 1})
    rc, err = sweep(path, tmp_path, capsys, "--max-steps", "1e20")
    model = coupling.setups(load_scenario(path))[0][1].model
    assert len(model.member_ids) + len(model.joint_ids) == 48
    per = budget.RESULT_BYTES + budget.RESULT_BYTES_PER_ITEM * 48
    assert rc == 2 and err.count("\n") == 1, err
    assert f": realisations.count: the sweep keeps 4e+07 results" in err
    assert f"about {budget._gb(4e7 * per)} of memory" in err and "run fewer realisations" in err


def test_the_memory_budget_counts_the_profiles_of_a_realisation_batch(tmp_path, capsys, no_run):
    """64 realisations in one batch: 64 profiles (each case its own), which dominate the batch; a
    --max-memory just below the estimate is refused naming the band and --batch, at it the sweep starts."""
    path = realisations_scenario(tmp_path, {"count": 64, "seed": 1}, speeds=("60 mph",))
    sc = load_scenario(path)
    sc.solver.max_steps = 1e20
    sc.outputs.history = False                       # as the sweep: realisations keep no histories
    groups = coupling.setups(sc)
    est = analysis.check_budget(sc, groups, analysis.selection(groups[0][1].model, sc), realisations=True,
                                batch_size=64)
    assert est.cases == 128 and est.parallel == 1 and est.profile_bytes > 0.5 * est.batch_bytes
    limit = est.memory
    rc, err = sweep(path, tmp_path, capsys, "--batch", 64, "--max-memory", f"{math.floor(limit) - 1} B")
    assert rc == 2 and f": tracks[0].irregularity.band: the sweep needs about {budget._gb(limit)}" in err, err
    assert "track profiles" in err and "a smaller --batch" in err
    with pytest.raises(Started):
        sweep(path, tmp_path, capsys, "--batch", 64, "--max-memory", f"{math.ceil(limit)} B")


def test_the_counted_batches_are_those_the_sweep_plans(tmp_path):
    """budget.realisation_batches against sweep.plan listing the cases: per dt the largest batch of a
    round, the batches of a round, and the case-steps of every round (7 realisations in rounds of 3)."""
    from bridge_sim import montecarlo, sweep as sweep_mod
    path = realisations_scenario(tmp_path, {"count": 7, "seed": 1, "round": 3})
    sc = load_scenario(path)
    groups = coupling.setups(sc)
    n_steps = np.empty(len(sc.speeds))
    dts = np.empty(len(sc.speeds))
    for idx, case in groups:
        n_steps[idx], dts[idx] = case.n_steps, case.dt
    for size in (2, 5, 128):
        batches, runs, in_round = budget.realisation_batches(sc, n_steps, dts, size)
        first = sweep_mod.plan(sc, size, realisations=[montecarlo.realisation(sc.realisations, 0, k) for k in range(3)])
        assert [b.size for b in batches] == [max(len(b) for b in first)] and in_round == len(first)
        assert all(b.max() == n_steps.max() for b in batches)
        planned = 0.0
        for start in range(0, 7, 3):                                  # the rounds montecarlo.run makes
            descs = [montecarlo.realisation(sc.realisations, 0, k) for k in range(start, min(start + 3, 7))]
            planned += sum(n_steps[c[1]] for b in sweep_mod.plan(sc, size, realisations=descs) for c in b)
        assert runs * n_steps.sum() == planned


def test_the_profile_estimate_bounds_a_realisation_batch(tmp_path):
    """budget.profile_memory of 64 cases against tracemalloc while coupling.setups makes their 64
    profiles (own seeds) and the batch's WheelRails."""
    import gc
    import tracemalloc
    from bridge_sim import irregularity
    path = realisations_scenario(tmp_path, {"count": 64, "seed": 1}, speeds=("60 mph",))
    sc = load_scenario(path)
    model = coupling.setups(sc)[0][1].model
    irregularity._REALISED.clear()
    gc.collect()
    tracemalloc.start()
    rails = coupling.setups(sc, speeds=[26.8224] * 64, seeds=range(5000, 5064), model=model)[0][1].rails
    held, top = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert len(rails.profiles) == 64
    est = budget.profile_memory(sc, model, 64, 64)
    assert top <= est <= 3 * top, (top, est)
