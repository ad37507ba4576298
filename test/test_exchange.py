"""The one step (bridge_sim/exchange.py): forces in any order, what is due, refusals, and the same
run as coupling.run_partitioned when each vehicle is its own sender (as the ROS nodes drive it)."""
from pathlib import Path

import numpy as np
import pytest

from bridge_sim import arema, coupling
from bridge_sim.case import Case
from bridge_sim.exchange import DUPLICATE, INCOMPLETE, WRONG_STEP, Refused, VehicleEnd
from bridge_sim.impact import StaticReference, load_static_reference, write_static_reference

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = str(ROOT / "config" / "scenarios" / "test_warren.yaml")
SPEED, IC = "60 mph", "bounce_roll"


@pytest.fixture(scope="module")
def case():
    return Case(SCENARIO, SPEED, IC)


def in_process_dofs(case):
    """DOF displacements of every step of coupling.run_partitioned (one sender for every vehicle)."""
    class Capture(coupling.Recorder):
        def record(self, n, t, D, active, body=None, contact=None, rows=None):
            super().record(n, t, D, active, body, contact, rows=rows)
            self.D.append(D[0].copy())
            self.cf.append(np.array(contact[0]))

    s = case.setup
    rec = Capture(s.model, 1, case.n_steps, [], [], False)
    rec.D, rec.cf = [], []
    tensile = coupling.run_partitioned(s, case.scenario, case.ic, rec)
    return np.array(rec.D), np.array(rec.cf), tensile


def test_per_vehicle_senders_in_any_order_match_run_partitioned(case):
    """Each vehicle its own component and sender, their forces put in alternating order: the same
    displacements and contact forces, step by step, as the in-process loop."""
    ex = case.exchange()
    V = len(case.vehicle_ids)
    assert V == 2
    ends = [VehicleEnd(case.vehicle_component([v]), case.n_steps) for v in range(V)]
    D, cf = [ex.displacement[0].copy()], []
    for n in range(case.n_steps + 1):
        assert ex.step == n
        contact = np.zeros(case.setup.layout.n_wheels)
        order = list(range(V)) if n % 2 else list(reversed(range(V)))
        for v in order:
            contact[case.wheels[v]] = ends[v].take(n, ex.kinematics(v))[0]
        cf.append(contact)
        if n == case.n_steps:
            assert all(e.finished for e in ends) and ex.due == []
            break
        for k, v in enumerate(order):
            assert ex.due == sorted(set(range(V)) - set(order[:k]))
            left = ex.put(v, n, ends[v].give())
            assert left == V - 1 - k
        assert ex.complete
        ex.advance()
        D.append(ex.displacement[0].copy())
    D_ref, cf_ref, tensile = in_process_dofs(case)
    assert len(D) == len(D_ref) == case.n_steps + 1
    scale = np.abs(D_ref).max()
    assert scale > 1e-3                                   # the bridge really moved (metres)
    np.testing.assert_allclose(np.array(D), D_ref, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(np.array(cf), cf_ref, rtol=1e-12)
    assert sum(int(e.component.tensile_steps.sum()) for e in ends) == int(tensile.sum())


def test_take_and_give_gives_the_numbers_of_take_then_give(case):
    """A vehicle node's fused step (one compiled call, arrays it reuses) against take() then give():
    the same bits every step, the initial-condition entries and the last step included, and the
    same run as the in-process loop."""
    runs = {}
    for fused in (False, True):
        ex = case.exchange()
        ends = [VehicleEnd(case.vehicle_component([v]), case.n_steps) for v in range(len(case.vehicle_ids))]
        forces, contact, reused = [], [], set()
        for n in range(case.n_steps + 1):
            cf, sent = [], []
            for v, end in enumerate(ends):
                if fused:
                    c, f = end.take_and_give(n, ex.kinematics(v))
                else:
                    c = end.take(n, ex.kinematics(v))
                    f = None if end.finished else end.give()
                cf.append(c[0].copy())
                if f is not None:
                    sent.append(f[0].copy())
                    reused.add((v, id(f)))
                    ex.put(v, n, f)
            contact.append(np.concatenate(cf))
            if n == case.n_steps:
                assert not sent and all(e.finished for e in ends)
                break
            forces.append(np.concatenate(sent))
            ex.advance()
        runs[fused] = (np.array(forces), np.array(contact), [int(e.component.tensile_steps.sum()) for e in ends],
                       ex.displacement.copy(), len(reused))
    split, fused = runs[False], runs[True]
    entries = {int(case.vehicle_component([v]).entry_step[0, 0]) for v in range(len(case.vehicle_ids))}
    assert entries - {0}, "a vehicle's initial condition applies after step 0: the fused step falls back there"
    np.testing.assert_array_equal(fused[0], split[0])
    np.testing.assert_array_equal(fused[1], split[1])
    assert fused[2] == split[2]
    np.testing.assert_array_equal(fused[3], split[3])
    # the fused step hands out its own two arrays again and again (a few others: steps 0, entries)
    assert fused[4] < split[4] / 10
    D_ref, cf_ref, _ = in_process_dofs(case)
    np.testing.assert_allclose(fused[1], cf_ref, rtol=1e-12)


def test_refusals(case):
    ex = case.exchange()
    f = [np.full((1, c), 1.0e5) for c in case.wheel_counts]
    assert ex.due == [0, 1] and not ex.complete
    with pytest.raises(Refused) as e:
        ex.advance()                                      # nothing in yet
    assert e.value.kind == INCOMPLETE and "vehicle car_1, vehicle car_2" in str(e.value)
    with pytest.raises(Refused) as e:
        ex.put(1, 1, f[1])                                # early: step 1 while the bridge is at 0
    assert e.value.kind == WRONG_STEP and str(e.value).startswith("wrong_step: ")
    assert ex.due == [0, 1]
    assert ex.put(1, 0, f[1]) == 1 and ex.due == [0]
    with pytest.raises(Refused) as e:
        ex.put(1, 0, 2 * f[1])                            # a second set: refused, the first kept
    assert e.value.kind == DUPLICATE and "car_2" in str(e.value)
    np.testing.assert_array_equal(ex.forces[:, case.wheels[1]], f[1])
    with pytest.raises(Refused):
        ex.advance()                                      # car_1 still due
    assert ex.put(0, 0, f[0]) == 0 and ex.complete
    ex.advance()
    assert ex.step == 1 and ex.due == [0, 1]
    with pytest.raises(Refused) as e:
        ex.put(0, 0, f[0])                                # late: step 0 is done
    assert e.value.kind == WRONG_STEP


def test_nothing_due_after_the_last_step(case):
    ex = case.exchange()
    ex.last = 1                                           # a one-step run
    for v, c in enumerate(case.wheel_counts):
        ex.put(v, 0, np.zeros((1, c)))
    ex.advance()
    assert ex.due == [] and not ex.complete
    with pytest.raises(Refused) as e:
        ex.put(0, 1, np.zeros((1, case.wheel_counts[0])))
    assert e.value.kind == WRONG_STEP and "last step" in str(e.value)


def test_vehicle_end_order(case):
    end = VehicleEnd(case.vehicle_component([0]), 2)
    with pytest.raises(Refused):
        end.give()                                        # forces before the kinematics
    kin = case.exchange().kinematics(0)
    with pytest.raises(Refused):
        end.take(1, kin)                                  # step 1 before step 0
    cf = end.take(0, kin)
    np.testing.assert_allclose(cf[0], case.setup.fleet.static_force[case.wheels[0]])   # at rest on the span's start
    with pytest.raises(Refused):
        end.take(0, kin)                                  # twice
    assert end.give().shape == (1, case.wheel_counts[0]) and end.step == 1


def test_response_is_the_models_one_map(case):
    model = case.setup.model
    D = np.random.default_rng(3).normal(size=(2, model.n)) * 1e-3
    defl, ux, force, stress = model.split_response(model.response(D))
    np.testing.assert_allclose(defl, -D @ model.Jv.T, rtol=1e-13, atol=1e-18)
    np.testing.assert_allclose(ux, D @ model.Ju.T, rtol=1e-13, atol=1e-18)
    np.testing.assert_allclose(force, D @ model.R.T, rtol=1e-13, atol=1e-6)
    np.testing.assert_allclose(stress, (D @ model.R.T) / model.stress_divisor, rtol=1e-13, atol=1e-3)
    nj, nm = len(model.joint_ids), len(model.member_ids)
    np.testing.assert_array_equal(model.response(D, nj + nm), model.response(D)[:, :nj + nm])
    ex = case.exchange()
    np.testing.assert_array_equal(ex.response(), model.response(ex.displacement))


def test_levels_never_alarm_on_undefined_impacts():
    gov = np.array([np.nan, 0.5, 0.95, 1.2, np.nan, 2.0])
    lim = np.array([0.0, 1.0, 1.0, 1.0, np.nan, np.nan])
    assert arema.levels(gov, lim, 0.9).tolist() == [arema.OK, arema.OK, arema.WARN, arema.ERROR, arema.OK, arema.OK]


@pytest.mark.parametrize("fmt", ["npz", "csv"])
def test_static_reference_file_round_trip(tmp_path, fmt):
    ref = StaticReference(["a", "b"], ["j1"], np.array([100.0, 0.1]), np.array([-10.0, -3e5]),
                          np.array([0.01]), np.array([-0.002]), np.array([0.3, np.nan]))
    path = tmp_path / f"ref.{fmt}"
    write_static_reference(path, ref)
    got = load_static_reference(path)
    assert got.member_ids == ["a", "b"] and got.joint_ids == ["j1"]
    for k in ("member_max", "member_min", "joint_max", "joint_min", "member_limit"):
        np.testing.assert_array_equal(getattr(got, k), getattr(ref, k))
