"""bridge_sim.ros.messages: core arrays <-> messages, and the checks of incoming messages.

No ROS graph here: messages go through rclpy's CDR serialization, as on the wire.
"""
import math
from pathlib import Path

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from bridge_sim import coupling
from bridge_sim.config import load_scenario
from bridge_sim.ros import messages as M
from bridge_sim_msgs.msg import BridgeResponse, WheelContactForces, WheelKinematics

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "config" / "scenarios" / "test_warren.yaml"


@pytest.fixture(scope="module")
def case():
    sc = load_scenario(SCENARIO)
    return coupling.setup(sc, [sc.speeds[0]])


def wire(msg):
    return deserialize_message(serialize_message(msg), type(msg))


def out_msg(out, buf):
    """What a subscriber gets from a raw buffer published by an *Out."""
    return deserialize_message(bytes(buf), out.type)


def test_kinematics_out_is_what_rclpy_serializes(case):
    ids, counts = list(case.fleet.ids), M.wheel_counts(case.fleet)
    assert counts == [8, 8]                      # two four-axle cars, two wheels per axle
    out = M.KinematicsOut(ids, counts, case.dt)
    rng = np.random.default_rng(1)
    arrays = [rng.normal(size=16) for _ in range(4)]
    got = out_msg(out, out.fill(7, *arrays))
    assert got.step == 7 and list(got.vehicle_ids) == ids and list(got.wheel_counts) == counts
    for name, a in zip(("position", "displacement", "velocity", "acceleration"), arrays):
        np.testing.assert_array_equal(M.f64(getattr(got, name)), a)
    assert (got.header.stamp.sec, got.header.stamp.nanosec) == M.stamp_parts(7, case.dt)
    # rclpy serializing the same message gives a buffer that decodes to the same fields
    ref = M.decode(serialize_message(got), WheelKinematics)
    mine = M.decode(bytes(out.buf), WheelKinematics)
    assert ref.step == mine.step == 7 and ref.vehicle_ids == mine.vehicle_ids == ids
    for name in ("position", "displacement", "velocity", "acceleration"):
        np.testing.assert_array_equal(getattr(ref, name), getattr(mine, name))
    # A second fill overwrites the same buffer in place.
    out.fill(8, *[a + 1 for a in arrays])
    assert out_msg(out, out.buf).step == 8
    np.testing.assert_array_equal(M.f64(out.message().velocity), arrays[2] + 1)


@pytest.mark.parametrize("frame_id, vid, n", [("", "car_1", 8), ("abc", "c", 0), ("bridge_17", "x" * 13, 5)])
def test_decode_forces_against_rclpy(frame_id, vid, n):
    msg = WheelContactForces(step=2**40 + 3, vehicle_id=vid, vehicle_index=5, tensile_count=11,
                             force=list(np.linspace(-1e5, 2e5, n)))
    msg.header.frame_id = frame_id
    msg.header.stamp.sec, msg.header.stamp.nanosec = -3, 999_999_999
    d = M.decode(serialize_message(msg), WheelContactForces)
    assert (d.sec, d.nanosec, d.frame_id, d.step, d.vehicle_id, d.vehicle_index, d.tensile_count) == \
        (-3, 999_999_999, frame_id, 2**40 + 3, vid, 5, 11)
    np.testing.assert_array_equal(d.force, np.linspace(-1e5, 2e5, n))
    raw = serialize_message(msg)
    end = M.walk(raw, M.FIELDS[WheelContactForces])["tensile_count"][0] + 4
    M.decode(raw[:end], WheelContactForces)
    with pytest.raises(ValueError):
        M.decode(raw[:end - 1], WheelContactForces)


def test_forces_and_state_out(case):
    fo = M.ForcesOut("car_2", 1, 8, case.dt)
    got = out_msg(fo, fo.fill(12, np.arange(8.0), 3))
    assert (got.step, got.vehicle_id, got.vehicle_index, got.tensile_count) == (12, "car_2", 1, 3)
    np.testing.assert_array_equal(M.f64(got.force), np.arange(8.0))
    so = M.StateOut("car_1", 3, 8, case.dt)
    got = out_msg(so, so.fill(4, np.array([1.0, 2, 3]), np.array([4.0, 5, 6]), np.array([7.0, 8, 9]),
                              np.full(8, 5e4), np.arange(8.0)))
    assert got.step == 4 and got.vehicle_id == "car_1"
    assert list(got.acceleration) == [7.0, 8, 9] and list(got.wheel_position) == list(np.arange(8.0))
    co = M.ClockOut(case.dt)
    c = out_msg(co, co.fill(1000))
    assert c.clock.sec * 10**9 + c.clock.nanosec == round(1000 * case.dt * 1e9)


def test_kinematics_in_reads_its_wheels(case):
    ids, counts = list(case.fleet.ids), M.wheel_counts(case.fleet)
    out = M.KinematicsOut(ids, counts, case.dt)
    kin_in = M.KinematicsIn(ids, counts, slice(8, 16), case.dt)
    a = [np.arange(16.0) + 100 * k for k in range(4)]
    step, pos, (w, wd, wdd) = kin_in.read(bytes(out.fill(3, *a)), 3)
    assert step == 3
    np.testing.assert_array_equal(pos, a[0][8:])
    np.testing.assert_array_equal(wdd[0], a[3][8:])
    assert w.shape == (1, 8)
    step, pos, reason = kin_in.read(bytes(out.fill(4, *a)), 3)
    assert (step, pos) == (4, None) and M.kind_of(reason) == M.WRONG_STEP
    bad = [x.copy() for x in a]
    bad[2][9] = np.nan
    assert M.kind_of(kin_in.read(bytes(out.fill(3, *bad)), 3)[2]) == M.NON_FINITE
    # Another layout (a frame id): decoded and checked the long way, same numbers.
    other = M.KinematicsOut(ids, counts, case.dt, frame_id="truss")
    step, pos, (w, wd, wdd) = kin_in.read(bytes(other.fill(3, *a)), 3)
    np.testing.assert_array_equal(wd[0], a[2][8:])
    # Someone else's vehicles (same layout): refused when fully checked, as the first steps are.
    alien = bytes(M.KinematicsOut(["car_1", "car_9"], counts, case.dt).fill(3, *a))
    assert M.kind_of(kin_in.read(alien, 3, full=True)[2]) == M.UNKNOWN_VEHICLE
    assert kin_in.read(bytes(out.fill(3, *a)), 3, full=True)[1] is not None
    assert M.kind_of(kin_in.read(b"\x00\x01\x00\x00\x01", 3)[2]) == M.WRONG_SIZE


def test_stamp_is_step_times_dt_in_integer_nanoseconds():
    msg = WheelKinematics()
    M.set_stamp(msg.header, 123457, 8.677757068531526e-4)
    ns = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
    assert ns == round(123457 * 8.677757068531526e-4 * 1e9)
    assert msg.header.stamp.sec == 107 and 0 <= msg.header.stamp.nanosec < 10**9


def test_response_is_the_model_maps_of_D(case):
    model = case.model
    out = M.ResponseOut(model, case.dt)
    D = np.random.default_rng(2).normal(size=model.n) * 1e-3
    got = out_msg(out, out.fill(3, D))
    defl, ux, force, stress = M.response_arrays(got)
    np.testing.assert_allclose(defl, model.joint_deflection(D), rtol=1e-13, atol=1e-18)
    np.testing.assert_allclose(ux, D @ model.Ju.T, rtol=1e-13, atol=1e-18)
    np.testing.assert_allclose(force, model.member_force(D), rtol=1e-13, atol=1e-6)
    np.testing.assert_allclose(stress, model.member_force(D) / model.member_area, rtol=1e-13, atol=1e-3)
    assert got.header.stamp.nanosec == round(3 * case.dt * 1e9)
    d = M.decode(bytes(out.buf), BridgeResponse)
    np.testing.assert_array_equal(d.member_stress, M.f64(got.member_stress))


def test_bridge_model_message(case):
    m = wire(M.bridge_model_msg(case.model, case.fleet, case.dt, 3929))
    assert m.name == "Test Warren truss (4 panels)"
    assert len(m.joint_ids) == 18 and m.joint_ids[:2] == ["1", "2"] and m.joint_ids[9] == "10"   # far plane: +9
    assert list(m.joint_planes).count("far") == 9
    assert len(m.member_ids) == 30 and m.member_ids[15] == "16" and m.member_kinds[4] == "top_chord"
    assert m.member_start[8] == "6" and m.member_end[8] == "2"
    assert math.isclose(m.member_area[0], 20 * 0.0254**2, rel_tol=1e-12)        # 20 in^2
    assert math.isclose(m.joint_x[1], 25 * 0.3048, rel_tol=1e-12)               # 25 ft
    assert list(m.vehicle_ids) == ["car_1", "car_2"] and list(m.wheel_counts) == [8, 8]
    assert m.dt == case.dt and m.n_steps == 3929


def forces(step=5, vid="car_2", index=1, values=None):
    """As the bridge sees it: decoded from the raw CDR."""
    msg = WheelContactForces()
    msg.step, msg.vehicle_id, msg.vehicle_index = step, vid, index
    msg.force = [1.0e5] * 8 if values is None else values
    return M.decode(serialize_message(msg), WheelContactForces)


@pytest.mark.parametrize("msg, kind", [
    (forces(), None),
    (forces(step=6), M.WRONG_STEP),
    (forces(step=4), M.WRONG_STEP),
    (forces(values=[1.0e5] * 7), M.WRONG_SIZE),
    (forces(values=[1.0e5] * 7 + [math.nan]), M.NON_FINITE),
    (forces(values=[-math.inf] + [1.0e5] * 7), M.NON_FINITE),
    (forces(index=2), M.UNKNOWN_VEHICLE),
    (forces(vid="car_9"), M.UNKNOWN_VEHICLE),
    (forces(vid="car_1"), M.UNKNOWN_VEHICLE),       # index 1 is car_2
])
def test_check_forces(msg, kind):
    reason = M.check_forces(msg, 5, ["car_1", "car_2"], [8, 8])
    if kind is None:
        assert reason is None
    else:
        assert M.kind_of(reason) == kind, reason


def test_check_kinematics(case):
    ids, counts = list(case.fleet.ids), M.wheel_counts(case.fleet)
    good = WheelKinematics(step=2, vehicle_ids=ids, wheel_counts=counts, position=[0.0] * 16,
                           displacement=[0.0] * 16, velocity=[0.0] * 16, acceleration=[0.0] * 16)
    assert M.check_kinematics(wire(good), 2, ids, counts) is None
    assert M.kind_of(M.check_kinematics(wire(good), 3, ids, counts)) == M.WRONG_STEP
    assert M.kind_of(M.check_kinematics(wire(good), 2, ["car_1", "car_3"], counts)) == M.UNKNOWN_VEHICLE
    good.velocity[3] = math.inf
    assert M.kind_of(M.check_kinematics(wire(good), 2, ids, counts)) == M.NON_FINITE
    good.velocity[3] = 0.0
    good.position = [0.0] * 15
    assert M.kind_of(M.check_kinematics(wire(good), 2, ids, counts)) == M.WRONG_SIZE


def test_vehicle_dofs():
    from bridge_sim.vehicles import Fleet
    active = np.array([[True, True, True], [True, False, False], [False, False, False]])
    fleet = Fleet(["a", "b", "c"], [], None, None, None, active, None, None, None, None, None, np.array([0, 1, 2]))
    assert [M.vehicle_dofs(fleet, v) for v in range(3)] == [3, 1, 0]



def test_forces_in_fast_path_and_fallback(case):
    ids, counts = list(case.fleet.ids), M.wheel_counts(case.fleet)
    reader = M.ForcesIn(ids, counts, case.dt)
    out = M.ForcesOut("car_2", 1, 8, case.dt)
    buf = bytes(out.fill(9, np.arange(8.0) * 1e4, 2))
    got = reader.read(buf)
    assert (got.step, got.vehicle_id, got.vehicle_index, got.tensile_count) == (9, "car_2", 1, 2)
    np.testing.assert_array_equal(got.force, np.arange(8.0) * 1e4)
    # The fast path: recognised as vehicle 1's, read into the row only when step and values are good.
    assert reader.vehicle_of(buf) == 1
    row = np.full((1, 8), -1.0)
    assert reader.read_into(buf, 1, 9, row) == (M.OK, 2)
    np.testing.assert_array_equal(row[0], np.arange(8.0) * 1e4)
    row[:] = -1.0
    assert reader.read_into(buf, 1, 10, row)[0] == M.STEP and (row == -1.0).all()
    nan = np.arange(8.0)
    nan[5] = np.nan
    assert reader.read_into(bytes(out.fill(9, nan, 0)), 1, 9, row)[0] == M.NOT_FINITE and (row == -1.0).all()
    # Same length, but the id does not belong to that index: read the long way, and refused.
    spoof = M.ForcesOut("car_1", 1, 8, case.dt)
    assert reader.read_into(bytes(spoof.fill(9, np.zeros(8), 0)), 1, 9, row)[0] == M.LAYOUT and (row == -1.0).all()
    got = reader.read(bytes(spoof.fill(9, np.zeros(8), 0)))
    assert got.vehicle_id == "car_1" and M.kind_of(M.check_forces(got, 9, ids, counts)) == M.UNKNOWN_VEHICLE
    # Another layout (frame id, 5 wheels): decoded, sizes kept, refused for the size.
    odd = M.ForcesOut("car_2", 1, 5, case.dt, frame_id="f")
    got = reader.read(bytes(odd.fill(9, np.ones(5), 0)))
    assert got.force.size == 5 and M.kind_of(M.check_forces(got, 9, ids, counts)) == M.WRONG_SIZE
    with pytest.raises(ValueError):
        reader.read(b"\x00\x01\x00\x00\x00")
