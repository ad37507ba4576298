"""ROS equals in-process (1e-9) with couplers: the vehicle nodes of a coupled train exchange their
coupler points on coupler_states every step (couplers.py, docs/ros.md "Couplers").

The test_warren crossing of test_ros_system.py (60 mph, dt = 5 ms) by three test cars joined by
universal joints (two couplers: the middle car's node takes part in both), entering with the
bounce-and-roll initial condition; its helpers compare the runs.
"""
import re
import signal

import numpy as np
import pytest
import yaml

from bridge_sim.errors import InputError
from bridge_sim.ros import launcher, mcap_io
from ros_helpers import run_killing
from test_ros_system import (REPO, RUN_TIMEOUT, SCENARIO_TEXT, SPEED, assert_rel, no_leftover_nodes,  # noqa: F401
                             no_rejections, reference)

IC = "bounce_roll"


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    """test_ros_system's scenario with a train of three coupled test cars."""
    tmp = tmp_path_factory.mktemp("ros_couplers")
    train = yaml.safe_load((REPO / "config" / "trains" / "test_two_cars.yaml").read_text())
    train["name"] = "Three coupled test cars"
    train["consist"][0]["count"] = 3
    train["couplers"] = "universal_joint"
    (tmp / "train.yaml").write_text(yaml.safe_dump(train))
    data = yaml.safe_load(SCENARIO_TEXT)
    data["trains"] = [{"train": str(tmp / "train.yaml"), "track": "main"}]
    data["name"] = "Test Warren, three coupled cars, 5 ms steps"
    out = tmp / "warren_coupled.yaml"
    out.write_text(yaml.safe_dump(data))
    return str(out)


def assert_matches_in_process(run, path):
    """Histories, envelopes and impacts of the ROS run against the in-process partitioned run."""
    ref = reference(path, IC)
    res = run.result
    assert res.n_steps == ref["n"]
    h = res.history
    diffs = {}
    for key, want in (("joint_deflection", "defl"), ("member_force", "force"), ("vehicle_state", "body"),
                      ("contact_force", "contact")):
        assert_rel(h[key], ref[want], key)
        diffs[key] = float(np.max(np.abs(h[key] - ref[want])) / np.max(np.abs(ref[want])))
    for k in ("member_max", "member_min", "joint_max", "joint_min"):
        assert_rel(res.dynamic[k], ref["sim"].dynamic[k], f"dynamic envelope {k}")
    for k in ("member_pos", "member_neg", "joint_pos"):
        assert_rel(res.impact[k], ref["sim"].impact[k], f"impact {k}")
    assert res.tensile_steps == ref["tensile"]
    print("\nROS vs in-process, max |difference| / max |value|: "
          + ", ".join(f"{k} {v:.2e}" for k, v in diffs.items()))
    # the joints hold: the coupler points of adjacent cars move together (y + l·φ), the cars bounce,
    # but while a joint takes up the offset of a car's entry (solver.coupler_ramp, couplers.ramp_left);
    # to 1 % of the bounce: these 5 ms steps do not resolve the stiff joint's own mode (about 10 ms),
    # and its 1.5 m ramp (11 steps at 60 mph) leaves about 0.5 % of the bounce ringing in it
    body = h["vehicle_state"]
    from bridge_sim.case import Case
    from bridge_sim.couplers import ramp_left, ramp_steps
    comp = Case(path, SPEED, IC).vehicle_component([0, 1, 2])
    delta = body.reshape(body.shape[0], -1) @ comp.couplers.C.T
    steps = ramp_steps(comp.couplers.couplers.ramp, comp.speeds, comp.dt)
    taking_up = np.array([ramp_left(comp.fleet_entry, m, steps, m).any() for m in range(body.shape[0])])
    assert 0 < taking_up.sum() < 0.2 * taking_up.size
    assert np.abs(body[:, :, 0]).max() > 1e-3
    assert np.abs(delta[~taking_up]).max() < 1e-2 * np.abs(body[:, :, 0]).max()


def test_separate_processes_match_in_process_run_with_couplers(scenario, tmp_path):
    run = launcher.run_system(scenario, SPEED, IC, tmp_path, timeout=RUN_TIMEOUT)
    assert set(run.returncodes) >= {"bridge", "vehicle_0", "vehicle_1", "vehicle_2", "recorder"}
    assert all(c == 0 for c in run.returncodes.values()), run.returncodes
    assert_matches_in_process(run, scenario)
    no_rejections(run)
    # the recorder has every vehicle's coupler state of every step but the last, and their couplers
    n = run.result.n_steps
    got = {}
    for r in mcap_io.read_messages(tmp_path / launcher.RECORDING, ["/coupler_states"]):
        m = r.message
        got.setdefault(m.vehicle_index, []).append(m.step)
        assert list(m.couplers) == {0: [0], 1: [0, 1], 2: [1]}[m.vehicle_index]
        assert len(m.displacement) == len(m.couplers)
    assert {v: sorted(s) for v, s in got.items()} == {v: list(range(n)) for v in range(3)}


def test_composed_run_matches_in_process_run_with_couplers(scenario, tmp_path):
    run = launcher.run_system(scenario, SPEED, IC, tmp_path, composed=True, timeout=RUN_TIMEOUT,
                              monitor=False, recorder=False)
    assert_matches_in_process(run, scenario)
    no_rejections(run)


def test_a_coupled_train_split_between_bridge_and_nodes_is_refused(scenario, tmp_path):
    """Vehicle 0 inside the bridge node, 1 and 2 as nodes: the bridge's share of the train would
    have no one to exchange coupler points with; refused naming the file and the key (the CLI's
    one line, exit 2)."""
    with pytest.raises(InputError) as err:
        launcher.run_system(scenario, SPEED, IC, tmp_path, composed=True, timeout=RUN_TIMEOUT,
                            vehicles=[1, 2], monitor=False, recorder=False)
    msg = str(err.value)
    assert msg.startswith(f"{scenario}: expected_vehicles: vehicles car_2, car_3 of a coupled train"), msg


def test_a_coupled_vehicle_node_that_never_starts_is_named(scenario, tmp_path):
    """vehicle_1 (the middle car, both couplers) never starts: the bridge stops at match_timeout
    naming it, its neighbours stop since the bridge went away; nothing hangs."""
    system = launcher.RosSystem(scenario, SPEED, IC, tmp_path, monitor=False, match_timeout=3.0)
    try:
        with pytest.raises(launcher.RosRunError) as err:
            system.run(RUN_TIMEOUT, skip=("vehicle_1",))
        codes = {n: p.poll() for n, p in system.procs.items()}
    finally:
        system.close()
    msg = str(err.value)
    assert "bridge_node failed (exit 1)" in msg and "not matched within 3 s" in msg, msg
    assert "vehicle car_2 (index 1) (node /vehicle_1: no subscriber on /wheel_kinematics)" in msg
    assert "car_1" not in msg and "car_3" not in msg                 # vehicle_0 and vehicle_2 were there
    assert codes["bridge"] == 1 and codes["vehicle_0"] == 1 and codes["vehicle_2"] == 1
    for v in ("vehicle_0", "vehicle_2"):
        assert "the bridge went away" in system.log_text(v)


def test_a_killed_coupled_vehicle_is_named_by_the_bridge(scenario, tmp_path):
    """vehicle_1 (the middle car) is killed mid-run: its neighbours wait for its coupler state, so
    the bridge misses all three cars' forces; it stops within step_timeout naming vehicle_1 as the
    one whose coupler state never came (or, if the kill landed between its coupler state and its
    forces, as the only silent car). The others stop by themselves."""
    system = launcher.RosSystem(scenario, SPEED, IC, tmp_path, step_timeout=2.0, monitor=False)
    error, codes, killed_step = run_killing(system, "vehicle_1", 100, RUN_TIMEOUT)
    msg = str(error)
    print(f"\n{msg}")
    car2 = "car_2 (index 1, node vehicle_1)"
    m = re.search(r"bridge_node failed \(exit 1\): .*vehicle (.*) sent no contact forces for step (\d+) within 2 s"
                  r"( \(coupled train: no coupler state for step \d+ from vehicle (.*)\))?", msg)
    assert m, msg
    silent_forces, stopped_at, silent_couplers = m.group(1), int(m.group(2)), m.group(4)
    assert silent_couplers == car2 or (silent_couplers is None and silent_forces == car2), msg
    assert f"no coupler state for step {stopped_at} " in msg or silent_couplers is None
    assert killed_step <= stopped_at < reference(scenario, IC)["n"]
    assert codes["bridge"] == 1 and codes["vehicle_1"] == -signal.SIGKILL
    assert codes["vehicle_0"] == 1 and codes["vehicle_2"] == 1
