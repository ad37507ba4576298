"""bridge_sim.measured: partial measured input keyed by id, against a twin.

The twin here is a hand-made response history (sines of known amplitude), the readings are the
twin's values times a gain plus known noise, so every envelope, impact, residual and alarm has a
closed form the monitor must give exactly.
"""
import numpy as np
import pytest

from bridge_sim.arema import ERROR, OK, WARN
from bridge_sim.measured import MeasuredMonitor

MEMBERS = ["1", "2", "3"]
JOINTS = ["A", "B"]
M_MAX, M_MIN = np.array([100.0, 50.0, 0.0]), np.array([-100.0, -80.0, -40.0])     # N
J_MAX, J_MIN = np.array([2e-3, 1e-3]), np.array([-1e-4, 0.0])                     # m, down +
AREA = np.array([2.0, 4.0, 5.0])                                                  # m^2
LIMIT = np.array([0.3, 0.3, 0.3])
DT_NS = 1_000_000                                                                 # 1 ms


def monitor(**kw):
    return MeasuredMonitor(MEMBERS, JOINTS, M_MAX, M_MIN, J_MAX, J_MIN, AREA, LIMIT, **kw)


def twin_row(n):
    """Twin at step n: member forces and joint deflections, smooth in n."""
    s = np.sin(0.01 * n)
    return np.array([1.5e-3 * s, 0.7e-3 * s]), np.array([90.0 * s, -70.0 * s, -30.0 * s])


def test_envelopes_impacts_and_residuals_are_the_closed_forms():
    mon = monitor(residual_threshold=0.2, warn_fraction=0.9)
    rng = np.random.default_rng(7)
    gain = {"SG-1": 1.43, "LC-2": 1.0, "LVDT-B": 1.0}
    readings = {k: [] for k in gain}
    noise = {k: [] for k in gain}
    offset_b = 0.5e-3                       # the transducer reads 0.5 mm too much: 50 % of its static range
    for n in range(0, 400):
        defl, force = twin_row(n)
        mon.twin(n * DT_NS, defl, force)
        if n % 10:
            continue                        # sensors at a tenth of the twin's rate
        e = rng.normal(size=3) * np.array([0.2, 0.5, 1e-6])
        values = {"SG-1": gain["SG-1"] * force[0] / AREA[0] + e[0],      # stress of member 1, Pa
                  "LC-2": force[1] + e[1],                                # axial force of member 2, N
                  "LVDT-B": defl[1] + offset_b + e[2]}                   # deflection of joint B, m
        for (name, q, i), v in zip([("SG-1", "stress", "1"), ("LC-2", "axial_force", "2"),
                                    ("LVDT-B", "deflection", "B")], values.values()):
            assert mon.add(name, q, i, v, n * DT_NS) is None
            readings[name].append(v)
        noise["SG-1"].append(values["SG-1"] - force[0] / AREA[0])
        noise["LC-2"].append(e[1])
        noise["LVDT-B"].append(values["LVDT-B"] - defl[1])
    t = mon.table()
    assert t["sensors"] == ["SG-1", "LC-2", "LVDT-B"]
    assert t["quantities"] == ["stress", "axial_force", "deflection"] and t["ids"] == ["1", "2", "B"]
    assert list(t["readings"]) == [40, 40, 40]
    for k, name in enumerate(t["sensors"]):
        r = np.array(readings[name])
        assert t["measured_max"][k] == r.max() and t["measured_min"][k] == r.min()
        assert t["last_value"][k] == r[-1]
        np.testing.assert_allclose(t["residual"][k], noise[name][-1], rtol=1e-9, atol=1e-15)
    # statics in the sensor's own quantity: a stress is the force over the area
    np.testing.assert_array_equal(t["static_max"], [M_MAX[0] / AREA[0], M_MAX[1], J_MAX[1]])
    np.testing.assert_array_equal(t["static_min"], [M_MIN[0] / AREA[0], M_MIN[1], J_MIN[1]])
    sg, lc, lv = (np.array(readings[n]) for n in t["sensors"])
    np.testing.assert_allclose(t["impact_positive"][0], sg.max() / (M_MAX[0] / AREA[0]) - 1, rtol=1e-14)
    np.testing.assert_allclose(t["impact_negative"][0], sg.min() / (M_MIN[0] / AREA[0]) - 1, rtol=1e-14)
    np.testing.assert_allclose(t["impact_negative"][1], lc.min() / M_MIN[1] - 1, rtol=1e-14)
    assert np.isnan(t["impact_negative"][2])                               # joint B has no upward static
    np.testing.assert_allclose(t["residual_ratio"][2], abs(noise["LVDT-B"][-1]) / J_MAX[1], rtol=1e-9)
    imp, res = mon.levels(t)
    # SG-1 reads 1.43 x the twin: its impact, 1.43 * 0.9 * sin(1.6) - 1 = 0.287, is above 0.9 x 0.3
    # (WARN) and below 0.3; LC-2 (noise only) stays OK
    assert 0.27 < t["impact"][0] < 0.3 and list(imp) == [WARN, OK, OK]
    # residuals: SG-1's last reading is 0.43 x 90 sin(3.9) / 2 = -13.3 Pa off, 0.27 of its static 50 Pa;
    # the transducer's offset is 0.5 of its static 1 mm; LC-2's noise (0.5 N) is far below 0.2 x 80 N
    assert abs(noise["SG-1"][-1] - 0.43 * 90 * np.sin(3.9) / 2) < 1.0
    np.testing.assert_allclose(t["residual_ratio"][0], abs(noise["SG-1"][-1]) / 50, rtol=1e-9)
    assert list(res) == [ERROR, OK, ERROR]
    assert mon.rejected == 0


def test_reading_between_twin_steps_is_interpolated_and_one_ahead_waits():
    mon = monitor()
    for n in range(3):
        mon.twin(n * DT_NS, *twin_row(n))
    mid = int(1.25 * DT_NS)
    assert mon.add("LC-1", "axial_force", "1", 0.0, mid) is None
    f1, f2 = twin_row(1)[1][0], twin_row(2)[1][0]
    t = mon.table()
    np.testing.assert_allclose(t["last_twin"][0], 0.75 * f1 + 0.25 * f2, rtol=1e-14)
    # a reading 3 steps ahead of the twin: no residual until the twin gets there
    assert mon.add("LC-1", "axial_force", "1", 7.0, 5 * DT_NS) is None
    assert mon.table()["last_value"][0] == 0.0
    for n in range(3, 6):
        mon.twin(n * DT_NS, *twin_row(n))
    t = mon.table()
    assert t["last_value"][0] == 7.0
    np.testing.assert_allclose(t["residual"][0], 7.0 - twin_row(5)[1][0], rtol=1e-14)


@pytest.mark.parametrize("args, text", [
    (("S", "strain", "1", 1.0), "unknown quantity 'strain'"),
    (("S", "stress", "99", 1.0), "no member '99'"),
    (("S", "deflection", "1", 1.0), "no joint '1'"),
    (("S", "axial_force", "1", float("nan")), "not finite"),
])
def test_unusable_readings_are_refused_and_counted(args, text):
    mon = monitor()
    mon.twin(0, *twin_row(0))
    reason = mon.add(*args, 0)
    assert text in reason
    assert mon.rejected == 1
    assert "S" not in mon.sensors or mon.sensors["S"].readings == 0


def test_a_sensor_keeps_its_quantity_and_id():
    mon = monitor()
    mon.twin(0, *twin_row(0))
    assert mon.add("S", "axial_force", "1", 1.0, 0) is None
    assert "before, now stress of 1" in mon.add("S", "stress", "1", 1.0, 0)
    assert mon.table()["readings"][0] == 1 and mon.rejected == 1


def test_impact_above_the_arema_limit_is_an_error():
    mon = monitor()
    for n in range(200):
        defl, force = twin_row(n)
        mon.twin(n * DT_NS, defl, force)
        mon.add("LC-3", "axial_force", "3", 2.0 * force[2], n * DT_NS)      # twice the twin: impact ~0.5
    t = mon.table()
    np.testing.assert_allclose(t["impact_negative"][0], 2.0 * 30.0 * np.sin(1.57) / 40.0 - 1, rtol=1e-12)
    assert np.isnan(t["impact_positive"][0])                   # member 3 has no tension static
    assert list(mon.levels(t)[0]) == [ERROR]


def test_readings_still_due_at_the_twins_end():
    """A sensor is due while its next reading, one interval after its latest, is not later than
    the twin's end: a monitor waits for those (a reading delayed on the way), not for others."""
    mon = monitor()
    for n in range(0, 81, 10):                        # every 10 ms up to 80 ms, then nothing
        assert mon.add("SG-1", "stress", "1", 1.0, n * DT_NS) is None
    for n in range(0, 451, 10):                       # every 10 ms up to 450 ms: complete
        assert mon.add("LC-2", "axial_force", "2", 1.0, n * DT_NS) is None
    for n in range(5, 446, 20):                       # every 20 ms up to 445 ms: its next, 465, is after the end
        assert mon.add("LVDT-B", "deflection", "B", 1e-4, n * DT_NS) is None
    assert mon.add("LVDT-A", "deflection", "A", 1e-4, 3 * DT_NS) is None     # read once: no interval
    end = 455 * DT_NS
    assert mon.due(end) == [("SG-1", 80 * DT_NS, 10 * DT_NS, 37)]          # 90, 100, ..., 450
    assert mon.due(460 * DT_NS)[1:] == [("LC-2", 450 * DT_NS, 10 * DT_NS, 1)]  # the next exactly at the end is due
    assert mon.due(80 * DT_NS) == []
    # a reading out of order (older than the latest) changes neither the latest nor the interval
    assert mon.add("SG-1", "stress", "1", 1.0, 50 * DT_NS) is None
    assert mon.due(end) == [("SG-1", 80 * DT_NS, 10 * DT_NS, 37)]
    # refused readings do not count
    assert mon.add("SG-1", "stress", "1", float("nan"), 90 * DT_NS) is not None
    assert mon.due(end)[0][1] == 80 * DT_NS
