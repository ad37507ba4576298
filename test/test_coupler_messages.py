"""CouplerState (the coupler round of a coupled train, docs/ros.md "Couplers"): what a vehicle
node sends is exactly the message rclpy reads, and the reader of the other vehicles' states takes
a good one at its fixed offsets and refuses a bad one with the reason the node logs."""
import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from bridge_sim.ros import messages as M
from bridge_sim_msgs.msg import CouplerState

IDS = ["car_1", "car_2", "car_3"]
SLOTS = {0: [0], 1: [0, 1], 2: [1]}       # three coupled cars: the middle one takes part in both joints
DT = 0.005


def test_fields_are_as_documented():
    assert CouplerState.get_fields_and_field_types() == {
        "header": "std_msgs/Header", "step": "uint64", "vehicle_id": "string", "vehicle_index": "uint32",
        "couplers": "sequence<uint32>", "displacement": "sequence<double>"}


def test_out_is_the_message_rclpy_reads():
    out = M.CouplerStateOut("car_2", 1, [0, 1], DT, "bridge")
    buf = out.fill(2**33 + 7, np.array([-1.25e-3, 3.5e-4]))
    msg = deserialize_message(bytes(buf), CouplerState)
    assert (msg.step, msg.vehicle_id, msg.vehicle_index, list(msg.couplers)) == (2**33 + 7, "car_2", 1, [0, 1])
    assert list(msg.displacement) == [-1.25e-3, 3.5e-4] and msg.header.frame_id == "bridge"
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == M.stamp_parts(2**33 + 7, DT)
    # the same message from rclpy's own serializer decodes to the same values
    d = M.decode(serialize_message(msg), CouplerState)
    assert d.step == msg.step and list(d.couplers) == [0, 1] and list(d.displacement) == [-1.25e-3, 3.5e-4]


def test_in_reads_each_vehicle_at_fixed_offsets():
    inn = M.CouplerStatesIn(IDS, SLOTS, DT, "bridge")
    for v, cs in SLOTS.items():
        vals = np.arange(1.0, len(cs) + 1) * (v + 1) * 1e-3
        buf = bytes(M.CouplerStateOut(IDS[v], v, cs, DT, "bridge").fill(12, vals))
        assert inn.vehicle_of(buf) == v
        out = np.zeros((1, len(cs)))
        assert inn.read_into(buf, v, 12, out) == (M.OK, 12)
        np.testing.assert_array_equal(out[0], vals)
        assert inn.read_into(buf, v, 13, out)[0] == M.STEP
    bad = bytes(M.CouplerStateOut("car_2", 1, [0, 1], DT, "bridge").fill(12, np.array([1.0, math.nan])))
    assert inn.read_into(bad, 1, 12, np.zeros((1, 2)))[0] == M.NOT_FINITE
    # another frame_id: not the fast layout, read in full and accepted
    for frame in ("elsewhere", "a frame of another length"):
        other = bytes(M.CouplerStateOut("car_3", 2, [1], DT, frame).fill(12, np.array([2e-3])))
        v = inn.vehicle_of(other)
        assert v is None or inn.read_into(other, v, 12, np.zeros((1, 1)))[0] == M.LAYOUT
    assert M.check_coupler_state(inn.read(other), 12, IDS, inn.slots) is None


@pytest.mark.parametrize("vid, index, couplers, values, step, kind", [
    ("car_9", 1, [0, 1], [0.0, 0.0], 12, M.UNKNOWN_VEHICLE),
    ("car_2", 1, [0, 1], [0.0, 0.0], 11, M.WRONG_STEP),
    ("car_2", 1, [1], [0.0], 12, M.WRONG_SIZE),
    ("car_2", 1, [0, 1], [0.0, math.inf], 12, M.NON_FINITE),
])
def test_bad_states_are_refused_with_their_kind(vid, index, couplers, values, step, kind):
    msg = M.decode(bytes(M.CouplerStateOut(vid, index, couplers, DT).fill(step, np.array(values))), CouplerState)
    reason = M.check_coupler_state(msg, 12, IDS, SLOTS)
    assert reason is not None and M.kind_of(reason) == kind, reason
