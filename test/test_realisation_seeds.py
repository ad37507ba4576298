"""The seeds of the realisations (montecarlo.realisation_seed, realisations.seed): unchanged by the
O(1) construction, and a base seed in the range that every consumer accepts.

* Realisation k's seed was child k of ``SeedSequence(base).spawn(k + 1)`` (03d72bb), which builds
  the k children before it: O(k) per realisation, O(k²) per run. It is now
  ``SeedSequence(base, spawn_key=(k,))``, the same child. The worked example (docs/probabilistic.md,
  config/scenarios/priest_river_fra4.yaml, base 447) stores no seeds in the repository (its
  realisations.csv and samples.npz are outputs), so its first seeds are pinned below as the spawn
  code of 03d72bb printed them (numpy 2.4), and the spawn code is run again here for bases from 0
  to 2**63 - 1 and k up to 4999.
* numpy's SeedSequence takes any whole number >= 0, but samples.npz keeps the base seed as an
  int64 (probreport): a seed of 2**70 ran the whole sweep and died in the report with an
  OverflowError. The range is now 0 ... 2**63 - 1, checked when the scenario is read.
"""
from pathlib import Path

import numpy as np
import pytest

from bridge_sim import cli, montecarlo
from bridge_sim.config import load_scenario
from bridge_sim.errors import InputError
from test_bad_input import assert_one_line, make_tree, run_inprocess

# realisation_seed(447, k), k = 0..5, and (447, 199), (447, 4999), as 03d72bb's spawn code gave them
WORKED_EXAMPLE = {0: 3954012366310230371, 1: 157295346490670246, 2: 6824583057930803419, 3: 2984992231683542754,
                  4: 3617398713494869148, 5: 2254721506791703023, 199: 1802294013135212569,
                  4999: 8605077061908932001}


def spawned(base, k):
    """03d72bb's realisation_seed: spawn k + 1 children and take the last."""
    child = np.random.SeedSequence(base).spawn(k + 1)[k]
    return int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))


def test_the_worked_example_keeps_its_seeds():
    assert {k: montecarlo.realisation_seed(447, k) for k in WORKED_EXAMPLE} == WORKED_EXAMPLE
    assert montecarlo.realisation_seed(447, 0) == montecarlo.realisation_seed(np.int64(447), np.int64(0))


@pytest.mark.parametrize("base", [0, 1, 447, 2**32, 2**63 - 1])
def test_seeds_equal_the_spawned_children(base):
    for k in (0, 1, 2, 49, 199, 1000, 2047, 4999):
        assert montecarlo.realisation_seed(base, k) == spawned(base, k), (base, k)


def test_a_seed_is_made_without_spawning_the_children_before_it(monkeypatch):
    """realisation_seed(base, k) spawns nothing (so it is O(1) in k): with SeedSequence.spawn made to
    fail it still gives realisation 10**12's seed, a whole number below 2**63."""
    real = np.random.SeedSequence

    class NoSpawn(real):
        def spawn(self, n):
            raise AssertionError(f"spawned {n} children")

    monkeypatch.setattr(np.random, "SeedSequence", NoSpawn)
    seed = montecarlo.realisation_seed(447, 10**12)
    monkeypatch.undo()
    assert 0 <= seed < 2**63
    assert seed == int(real(447, spawn_key=(10**12,)).generate_state(1, np.uint64)[0]) >> 1


FRA4 = {"model": "fra", "class": 4, "seed": 1}


def _tree(tmp_path, seed, count=1):
    def mutate(d):
        d["tracks"][0]["irregularity"] = dict(FRA4)
        d["speeds"] = ["50 mph"]
        d["initial_conditions"] = [{"name": "none"}]
        d["realisations"] = {"count": count, "seed": seed}
    return make_tree(tmp_path, scenario=mutate)


@pytest.mark.parametrize("seed", [2**63, 2**70, 10**400])
def test_a_base_seed_beyond_int64_is_refused_when_read(tmp_path, capsys, seed):
    paths = _tree(tmp_path, seed)
    with pytest.raises(InputError, match="realisations.seed"):
        load_scenario(paths["scenarios"])
    rc, err = run_inprocess(["sweep", paths["scenarios"], "--quiet", "--workers", "1", "--out", tmp_path / "out"], capsys)
    assert_one_line(rc, err, paths["scenarios"], "realisations.seed", "2**63 - 1", "64-bit")
    assert not (tmp_path / "out" / "realisations.csv").exists()


def test_the_largest_base_seed_runs_through_the_report(tmp_path, capsys):
    """2**63 - 1 is accepted, and the report keeps it: samples.npz's base_seed, realisations.csv's seed."""
    import csv
    paths = _tree(tmp_path, 2**63 - 1)
    out = Path(tmp_path / "out")
    assert cli.main(["sweep", str(paths["scenarios"]), "--quiet", "--workers", "1", "--out", str(out)]) == 0
    capsys.readouterr()
    with np.load(out / "samples.npz") as z:
        assert int(z["base_seed"]) == 2**63 - 1
    rows = list(csv.DictReader(open(out / "realisations.csv")))
    assert [int(r["seed"]) for r in rows] == [spawned(2**63 - 1, 0)]
