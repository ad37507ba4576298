"""Outputs nobody listens to are not built: a vehicle node sends vehicle_state only while it has
subscribers, and its contact forces (and their numbers) do not depend on that.

The node is driven in process by raw WheelKinematics buffers from the in-process bridge
component, so the test needs no second process and no timing.
"""
import os
from pathlib import Path

import numpy as np

from bridge_sim import coupling
from bridge_sim.ros import messages
from bridge_sim.ros.launcher import DomainLease
from bridge_sim_msgs.msg import WheelContactForces
from ros_helpers import context_fixture

REPO = Path(__file__).resolve().parents[1]
SCENARIO = str(REPO / "config" / "scenarios" / "test_warren.yaml")
LEASE = DomainLease()
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


ctx = context_fixture(LEASE.domain_id)


def drive(ctx, name, listening, steps=40):
    """A vehicle_0 node fed `steps` kinematics; returns (states sent, forces sent as arrays)."""
    from rclpy.parameter import Parameter
    from bridge_sim.ros import lockstep
    from bridge_sim.ros.vehicle_node import VehicleNode
    node = VehicleNode(vehicle_index=0, context=ctx, namespace=name,
                       parameter_overrides=[Parameter("scenario", value=SCENARIO),
                                            Parameter("speed", value="200 mph"),
                                            Parameter("state_subscribers", value=0)])
    try:
        sent = {"state": [], "forces": []}
        node._publish_state = lambda buf: sent["state"].append(bytes(buf))
        node._publish_forces = lambda buf: sent["forces"].append(
            np.array(messages.decode(bytes(buf), WheelContactForces).force))
        node._state_count = lambda: 1 if listening else 0
        lockstep_wait, lockstep.wait_for_graph = lockstep.wait_for_graph, lambda *a, **k: None
        s = node.case.setup
        bridge = coupling.BridgeComponent(s.model, s.layout, "newmark", s.dt, s.speeds, s.fleet.Mu)
        out = messages.KinematicsOut(node.case.vehicle_ids, node.case.wheel_counts, s.dt)
        forces = np.tile(s.fleet.static_force, (1, 1))
        try:
            for n in range(steps):
                w, wd, wdd = bridge.kinematics()
                node._on_kinematics(bytes(out.fill(n, bridge.positions(n)[0], w[0], wd[0], wdd[0])))
                forces[0, node.wheels] = sent["forces"][-1]
                bridge.step(forces)
        finally:
            lockstep.wait_for_graph = lockstep_wait
        assert node.error is None and node.step == steps
        return sent
    finally:
        node.destroy_node()


def test_vehicle_state_only_while_someone_listens(ctx):
    quiet = drive(ctx, "/quiet", listening=False)
    heard = drive(ctx, "/heard", listening=True)
    assert len(heard["state"]) == 40 and len(quiet["state"]) == 1          # step 0 is always sent
    assert len(quiet["forces"]) == len(heard["forces"]) == 40
    np.testing.assert_array_equal(np.array(quiet["forces"]), np.array(heard["forces"]))
    assert np.ptp(np.array(heard["forces"])) > 0                           # the forces really vary
