"""A lifecycle manager deactivating the bridge in the middle of a run (issue 10, "Parameters and
lifecycle": "deactivate and cleanup: as a lifecycle manager expects. Test the transitions").

While the bridge is inactive no step advances; the vehicles, whose wall-clock step timeout is
shorter than the hold, do not fail (they see the bridge's transition_event and count no time while
it reports itself inactive); reactivated, the run completes, and its impact.csv is byte-identical
to that of an uninterrupted run.
"""
import time

import pytest

from bridge_sim.ros import launcher
from test_ros_ops import _client_node
from test_ros_system import RUN_TIMEOUT, SCENARIO_TEXT, SPEED, no_leftover_nodes  # noqa: F401

STEP_TIMEOUT = 2.0          # the bridge's; the vehicles get 5 s more (nodes.node_specs): 7 s
HOLD = 10.0                 # s the bridge is held inactive: longer than any of those timeouts


@pytest.fixture(scope="module")
def long_scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("lifecycle") / "warren_05ms.yaml"
    path.write_text(SCENARIO_TEXT.replace('dt: "5 ms"', 'dt: "0.5 ms"'))       # 4,546 steps
    return str(path)


def _answer(node, cli, request, timeout=30.0):
    from rclpy.executors import SingleThreadedExecutor
    ex = SingleThreadedExecutor(context=node.context)
    ex.add_node(node)
    fut = cli.call_async(request)
    ex.spin_until_future_complete(fut, timeout_sec=timeout)
    ex.remove_node(node)
    assert fut.done(), f"{cli.srv_name}: no answer within {timeout} s"
    return fut.result()


def _run(scenario, out, on_poll=None):
    system = launcher.RosSystem(scenario, SPEED, "bounce_roll", out, step_timeout=STEP_TIMEOUT)
    try:
        run = system.run(RUN_TIMEOUT + 2 * HOLD, on_poll=on_poll)
    finally:
        system.close()
    return system, run


def test_bridge_deactivated_mid_run_holds_the_lockstep_and_the_run_completes_unchanged(long_scenario, tmp_path):
    from lifecycle_msgs.msg import State, Transition
    from lifecycle_msgs.srv import ChangeState, GetState

    _, plain = _run(long_scenario, tmp_path / "plain")
    reference = (tmp_path / "plain" / "impact.csv").read_bytes()
    N = plain.case.n_steps
    assert N > 4000 and sorted(plain.collector.response) == list(range(N + 1))

    seen = {}
    client = {}

    def manage(system, codes):
        if "done" in seen:
            return
        if not client:
            client["ctx"], client["node"] = _client_node(system.domain_id)
            client["change"] = client["node"].create_client(ChangeState, "/bridge/change_state")
            client["get"] = client["node"].create_client(GetState, "/bridge/get_state")
        node, col = client["node"], system.collector
        if not (client["change"].service_is_ready() and client["get"].service_is_ready()) or col.last_step < 300:
            return

        def change(tid):
            return _answer(node, client["change"], ChangeState.Request(transition=Transition(id=tid))).success
        seen["ok_off"] = change(Transition.TRANSITION_DEACTIVATE)
        seen["asked_at"] = col.last_step
        seen["state"] = _answer(node, client["get"], GetState.Request()).current_state.id
        t0 = time.monotonic()
        while time.monotonic() - t0 < 1.0:           # the step under way when deactivated completes
            system.poll(0.05)
        seen["settled"] = col.last_step
        while time.monotonic() - t0 < HOLD:
            seen["codes"] = system.poll(0.05)
        seen["after_hold"] = col.last_step
        seen["ok_on"] = change(Transition.TRANSITION_ACTIVATE)
        seen["done"] = True

    try:
        system, run = _run(long_scenario, tmp_path / "held", manage)
    finally:
        if client:
            client["node"].destroy_node()
            client["ctx"].shutdown()
    assert seen.get("done"), "the bridge's lifecycle services were never ready during the run"
    assert seen["ok_off"] and seen["state"] == State.PRIMARY_STATE_INACTIVE and seen["ok_on"]
    # Held: from a second after the deactivation to the end of the hold, no response came (no step ran).
    assert 300 <= seen["asked_at"] <= seen["settled"] == seen["after_hold"] < N, seen
    # No node failed or left during the hold (the vehicles' 7 s step timeout did not run).
    assert all(c is None for c in seen["codes"].values()), seen["codes"]
    assert all(c == 0 for c in run.returncodes.values()), run.returncodes
    assert sorted(run.collector.response) == list(range(N + 1))
    for name in ("vehicle_0", "vehicle_1"):
        assert "no kinematics" not in system.log_text(name)
    # The bridge said so on diagnostics: held, then active again at the step it was held at.
    said = [d["message"] for d in run.collector.diagnostics if d["name"] == "bridge_sim: lockstep"]
    assert any(m.startswith("inactive: no further step is requested") for m in said), said
    assert f"active again at step {seen['settled']}" in said, said
    assert (tmp_path / "held" / "impact.csv").read_bytes() == reference
