"""Measured input, partial and keyed by id: a few sensors on the real bridge against the twin.

A real bridge has a few strain gauges, a load cell, a displacement transducer, each read at its
own rate. Each reading names its sensor, its quantity (``stress`` Pa or ``axial_force`` N of a
member, tension positive; ``deflection`` m of a joint, down positive), the member or joint id and
its time. :class:`MeasuredMonitor` keeps, per sensor:

* the running envelope of its readings and their impact factors against the quasi-static
  envelope of the same quantity (R-447 §5, ``impact.impact``: I = max|Λd| − 1 per sign; a stress
  has the axial force's impact, the divisor being constant);
* the residual between reading and twin at the reading's time (the twin's response linearly
  interpolated between the two steps around it; a reading ahead of the twin waits for it);
* alarm levels: the measured impact against the member's AREMA limit, and the residual, as a
  fraction of the sensor's largest static value, against ``residual_threshold`` (WARN above
  ``warn_fraction`` of either, ERROR above it).

No ROS here: the monitor node only translates MeasuredValue messages into :meth:`add` calls.
"""
import bisect
from dataclasses import dataclass, field

import numpy as np

from .arema import levels as alarm_levels
from .impact import impact

STRESS, AXIAL_FORCE, DEFLECTION = "stress", "axial_force", "deflection"
QUANTITIES = (STRESS, AXIAL_FORCE, DEFLECTION)
UNITS = {STRESS: "Pa", AXIAL_FORCE: "N", DEFLECTION: "m"}


@dataclass
class Sensor:
    name: str
    quantity: str
    id: str
    column: int            # column of the twin's response row [deflections..., forces...]
    scale: float           # reading = scale * that column (1 / area for a stress)
    static_max: float
    static_min: float
    limit: float           # AREMA limit (fraction), NaN for a joint
    readings: int = 0
    measured_max: float = -np.inf
    measured_min: float = np.inf
    last_value: float = np.nan
    last_twin: float = np.nan
    last_ns: int = -1
    pending: list = field(default_factory=list)     # [(t_ns, value)] ahead of the twin
    newest_ns: int = -1    # time of the latest reading taken
    period_ns: int = 0     # the interval before it: when the next reading is due


class MeasuredMonitor:
    """Running envelopes, impacts and twin residuals of the sensors that report.

    Takes in: readings (:meth:`add`) and the twin's response per step (:meth:`twin`).
    Gives out: :meth:`table` (arrays per sensor, in order of first reading) and :meth:`levels`.
    """

    def __init__(self, member_ids, joint_ids, member_static_max, member_static_min, joint_static_max,
                 joint_static_min, member_divisor, member_limit, warn_fraction=0.9, residual_threshold=0.2,
                 history_steps=20000):
        self.member_pos = {m: i for i, m in enumerate(member_ids)}
        self.joint_pos = {j: i for i, j in enumerate(joint_ids)}
        self.nj = len(joint_ids)
        self.static_max = np.concatenate([np.asarray(joint_static_max, float), np.asarray(member_static_max, float)])
        self.static_min = np.concatenate([np.asarray(joint_static_min, float), np.asarray(member_static_min, float)])
        self.divisor = np.asarray(member_divisor, float) if member_divisor is not None else np.full(len(member_ids), np.nan)
        self.limit = np.asarray(member_limit, float)
        self.warn_fraction, self.residual_threshold = float(warn_fraction), float(residual_threshold)
        self.history_steps = int(history_steps)
        self.sensors = {}                # name -> Sensor, in order of first reading
        self.rejected = 0
        self.reset_twin()

    # ------------------------------------------------------------ the twin
    def reset_twin(self):
        """Forget the twin's history (a new run); readings and envelopes are kept."""
        self._t = []                     # twin times (ns), increasing
        self._rows = []                  # twin rows [deflections..., forces...] at those times

    def twin(self, t_ns, deflection, force):
        """The twin's response at time t_ns (one step); resolves readings that waited for it."""
        if self._t and t_ns <= self._t[-1]:
            self.reset_twin()
        self._t.append(int(t_ns))
        self._rows.append(np.concatenate([np.asarray(deflection, float), np.asarray(force, float)]))
        if len(self._t) > self.history_steps:
            cut = len(self._t) - self.history_steps // 2
            del self._t[:cut], self._rows[:cut]
        for s in self.sensors.values():
            while s.pending and s.pending[0][0] <= t_ns:
                self._residual(s, *s.pending.pop(0))

    def twin_at(self, column, t_ns):
        """The twin's value of a response column at t_ns (linear between steps), or NaN if that
        time is outside the history held."""
        t = self._t
        k = bisect.bisect_left(t, t_ns)
        if k == len(t) or (k == 0 and t[0] != t_ns):
            return np.nan
        if t[k] == t_ns:
            return float(self._rows[k][column])
        w = (t_ns - t[k - 1]) / (t[k] - t[k - 1])
        return float((1.0 - w) * self._rows[k - 1][column] + w * self._rows[k][column])

    # ------------------------------------------------------------ readings
    def sensor(self, name, quantity, target):
        """The Sensor for a reading (registered at its first), or a reason string if unusable."""
        s = self.sensors.get(name)
        if s is not None:
            if (s.quantity, s.id) != (quantity, target):
                return f"sensor {name!r} measured {s.quantity} of {s.id} before, now {quantity} of {target}"
            return s
        if quantity not in QUANTITIES:
            return f"sensor {name!r}: unknown quantity {quantity!r} (known: {', '.join(QUANTITIES)})"
        if quantity == DEFLECTION:
            if target not in self.joint_pos:
                return f"sensor {name!r}: no joint {target!r} in the model"
            col, scale, limit = self.joint_pos[target], 1.0, np.nan
        else:
            if target not in self.member_pos:
                return f"sensor {name!r}: no member {target!r} in the model"
            i = self.member_pos[target]
            col, limit = self.nj + i, float(self.limit[i])
            scale = 1.0 / self.divisor[i] if quantity == STRESS else 1.0
            if not np.isfinite(scale):
                return f"sensor {name!r}: member {target!r} has no cross-section for a stress"
        lo, hi = sorted((scale * self.static_min[col], scale * self.static_max[col]))
        s = self.sensors[name] = Sensor(name, quantity, target, col, scale, hi, lo, limit)
        return s

    def add(self, name, quantity, target, value, t_ns):
        """Take one reading; returns None, or the reason it was rejected (and counts it)."""
        s = self.sensor(name, quantity, target)
        if isinstance(s, str) or not np.isfinite(value):
            self.rejected += 1
            return s if isinstance(s, str) else f"sensor {name!r}: reading {value!r} is not finite"
        value = float(value)
        s.readings += 1
        if t_ns > s.newest_ns:
            if s.newest_ns >= 0:
                s.period_ns = int(t_ns) - s.newest_ns
            s.newest_ns = int(t_ns)
        s.measured_max, s.measured_min = max(s.measured_max, value), min(s.measured_min, value)
        if self._t and t_ns > self._t[-1]:
            s.pending.append((int(t_ns), value))
        else:
            self._residual(s, int(t_ns), value)
        return None

    def _residual(self, s, t_ns, value):
        if t_ns < s.last_ns:
            return
        s.last_ns, s.last_value = t_ns, value
        s.last_twin = s.scale * self.twin_at(s.column, t_ns)

    def due(self, end_ns):
        """Sensors whose readings should still come by time ``end_ns`` (the twin's final step): the
        next reading, at the sensor's last interval after its latest, is not later than end_ns.
        [(name, latest reading ns, interval ns, readings due)]; a sensor read once has no interval."""
        return [(s.name, s.newest_ns, s.period_ns, (int(end_ns) - s.newest_ns) // s.period_ns)
                for s in self.sensors.values() if s.period_ns > 0 and s.newest_ns + s.period_ns <= end_ns]

    # ------------------------------------------------------------ results
    def table(self):
        """Per sensor, in order of first reading: names, quantities, ids, and arrays readings,
        last_value, last_twin, residual, residual_ratio, static_max, static_min, measured_max,
        measured_min, impact_positive, impact_negative, impact, arema_limit."""
        ss = list(self.sensors.values())
        a = lambda name: np.array([getattr(s, name) for s in ss], float)  # noqa: E731
        t = {k: a(k) for k in ("last_value", "last_twin", "static_max", "static_min", "measured_max", "measured_min")}
        t["readings"] = np.array([s.readings for s in ss], np.int64)
        t["arema_limit"] = a("limit")
        t["residual"] = t["last_value"] - t["last_twin"]
        scale = np.maximum(np.abs(t["static_max"]), np.abs(t["static_min"]))
        with np.errstate(divide="ignore", invalid="ignore"):
            t["residual_ratio"] = np.where(scale > 0, np.abs(t["residual"]) / scale, np.nan)
        t["impact_positive"], t["impact_negative"], t["impact"] = impact(
            t["measured_max"], t["measured_min"], t["static_max"], t["static_min"])
        t["sensors"] = [s.name for s in ss]
        t["quantities"] = [s.quantity for s in ss]
        t["ids"] = [s.id for s in ss]
        return t

    def levels(self, table=None):
        """(impact level, residual level) per sensor: arema.OK / WARN / ERROR."""
        t = self.table() if table is None else table
        return (alarm_levels(t["impact"], t["arema_limit"], self.warn_fraction),
                alarm_levels(t["residual_ratio"], np.full(len(t["sensors"]), self.residual_threshold),
                             self.warn_fraction))
