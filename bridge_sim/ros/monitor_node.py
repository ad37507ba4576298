"""The monitor node: running impact envelopes of every member and joint, both signs (R-447 §5).

Input: BridgeResponse per step (a live run, a replayed recording, or measured responses another
system publishes in the same message type) and, optionally, the latched BridgeModel (checks the
member / joint order and gives n_steps). The static reference Γsm comes from the scenario
(``scenario``, ``speed``, ``initial_condition``: coupling.setup + static.static_pass, the same
quasi-static pass ``bridge-sim run`` uses) or from a file (``static_reference``: npz or CSV, see
:func:`load_static_reference`). The envelopes are ``impact.ImpactMonitor``s; no physics here.

Output: ImpactEnvelope every ``publish_every`` steps (or at ``rate`` Hz of simulated time) and at
the last step; a DiagnosticArray whenever a member's running impact first passes
``warn_fraction`` × its AREMA limit (WARN) or the limit itself (ERROR), and at the end; at the
end (final step, or SIGINT/SIGTERM) ``impact.csv`` in ``output_dir`` (results.write_impact_csv).
"""
import csv
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rclpy.node import Node

from ..errors import InputError
from ..impact import ImpactMonitor
from . import topics

OK, WARN, ERROR = 0, 1, 2
DIAG_NAME = "bridge_sim: impact"
SI_UNITS = {"length": "m", "deflection": "m", "force": "N", "moment": "N*m", "stress": "Pa", "speed": "m/s", "time": "s"}
STATIC_KEYS = ("member_ids", "joint_ids", "member_static_max", "member_static_min", "joint_static_max", "joint_static_min")


@dataclass
class StaticReference:
    """Γsm per member (axial force N, tension +; girder: moment N m) and per joint (deflection m,
    down +), both signs; AREMA limits (fraction) per member, NaN where unknown."""
    member_ids: list
    joint_ids: list
    member_max: np.ndarray
    member_min: np.ndarray
    joint_max: np.ndarray
    joint_min: np.ndarray
    member_limit: np.ndarray
    member_kinds: list = None
    member_planes: list = None
    joint_planes: list = None
    member_divisor: np.ndarray = None     # area (truss) or section modulus (girder), for stresses
    girder: bool = False
    units: dict = None                    # report units of impact.csv
    speed: float = float("nan")
    speed_label: str = ""
    initial_condition: str = ""
    name: str = ""

    def reorder(self, member_ids, joint_ids, where):
        """The same reference in another member / joint order (e.g. a BridgeModel's)."""
        mi = _index(self.member_ids, member_ids, where, "member")
        ji = _index(self.joint_ids, joint_ids, where, "joint")
        pick = lambda a, i: None if a is None else (np.asarray(a)[i] if isinstance(a, np.ndarray) else [a[k] for k in i])  # noqa: E731
        return StaticReference(list(member_ids), list(joint_ids), self.member_max[mi], self.member_min[mi],
                               self.joint_max[ji], self.joint_min[ji], self.member_limit[mi],
                               pick(self.member_kinds, mi), pick(self.member_planes, mi), pick(self.joint_planes, ji),
                               pick(self.member_divisor, mi), self.girder, self.units, self.speed, self.speed_label,
                               self.initial_condition, self.name)


def _index(have, want, where, what):
    pos = {k: i for i, k in enumerate(have)}
    missing = [w for w in want if w not in pos]
    extra = set(have) - set(want)
    if missing or extra:
        parts = ([f"{what}s {missing[:5]} are not in the static reference"] if missing else []) + \
                ([f"its {what}s {sorted(extra)[:5]} are not in the model"] if extra else [])
        raise InputError(where, f"{what}_ids", f"the {what}s differ from the static reference's: " + "; ".join(parts))
    return np.array([pos[w] for w in want], int)


def static_reference_from_scenario(scenario_path, speed=None, ic_name=None, steam=False):
    """Γsm and AREMA limits of a scenario's bridge and train (speed only fixes the case's set-up)."""
    from .. import arema
    from ..static import static_pass
    from .bridge_node import Case
    case = Case(scenario_path, speed, ic_name)
    s, sc = case.setup, case.scenario
    model = s.model
    st = static_pass(model, s.fleet, s.layout, s.travel)
    return StaticReference(list(model.member_ids), list(model.joint_ids), st.member_max, st.member_min,
                           st.joint_max, st.joint_min, np.asarray(arema.scenario_limits(model, sc, steam=steam), float),
                           list(model.member_kinds), list(model.member_planes), list(model.joint_planes),
                           np.asarray(model.stress_divisor, float), sc.bridge.kind == "girder", dict(sc.outputs.units),
                           case.speed, case.speed_label, case.ic.name, sc.bridge.name)


def write_static_reference(path, ref):
    """Save a StaticReference as npz (SI, keys of :data:`STATIC_KEYS` + member_arema_limit) or CSV."""
    path = Path(path)
    if path.suffix == ".npz":
        np.savez(path, member_ids=np.array(ref.member_ids), joint_ids=np.array(ref.joint_ids),
                 member_static_max=ref.member_max, member_static_min=ref.member_min,
                 joint_static_max=ref.joint_max, joint_static_min=ref.joint_min, member_arema_limit=ref.member_limit)
        return
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["item", "id", "static_max [N | m]", "static_min [N | m]", "arema_limit [-]"])
        for i, mid in enumerate(ref.member_ids):
            w.writerow(["member", mid, repr(float(ref.member_max[i])), repr(float(ref.member_min[i])),
                        repr(float(ref.member_limit[i]))])
        for i, jid in enumerate(ref.joint_ids):
            w.writerow(["joint", jid, repr(float(ref.joint_max[i])), repr(float(ref.joint_min[i])), ""])


def load_static_reference(path):
    """Static reference from a file.

    * ``.npz``: arrays member_ids, joint_ids, member_static_max, member_static_min, joint_static_max,
      joint_static_min (SI: N, m down +) and optionally member_arema_limit (fraction);
    * ``.csv``: header ``item,id,static_max,static_min[,arema_limit]`` (unit suffixes such as
      ``static_max [N | m]`` allowed), one row per member (item ``member``, N) and joint (``joint``, m).
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(path, "static_reference", "no such file")
    if p.suffix == ".npz":
        try:
            z = np.load(p, allow_pickle=False)
        except Exception as e:
            raise InputError(path, "static_reference", f"cannot read as npz: {e}") from None
        for k in STATIC_KEYS:
            if k not in z:
                raise InputError(path, k, "missing array")
        mids, jids = [str(x) for x in z["member_ids"]], [str(x) for x in z["joint_ids"]]
        arr = {k: np.asarray(z[k], float) for k in STATIC_KEYS[2:]}
        lim = np.asarray(z["member_arema_limit"], float) if "member_arema_limit" in z else np.full(len(mids), np.nan)
        for k, n in (("member_static_max", len(mids)), ("member_static_min", len(mids)), ("joint_static_max", len(jids)),
                     ("joint_static_min", len(jids))):
            if arr[k].shape != (n,):
                raise InputError(path, k, f"has shape {arr[k].shape}, expected ({n},)")
        if lim.shape != (len(mids),):
            raise InputError(path, "member_arema_limit", f"has shape {lim.shape}, expected ({len(mids)},)")
        return StaticReference(mids, jids, arr["member_static_max"], arr["member_static_min"],
                               arr["joint_static_max"], arr["joint_static_min"], lim)
    if p.suffix != ".csv":
        raise InputError(path, "static_reference", "expected a .npz or .csv file")
    rows = {"member": [], "joint": []}
    with open(p, newline="") as f:
        reader = csv.reader(f)
        try:
            head = [h.split("[")[0].strip() for h in next(reader)]
        except StopIteration:
            raise InputError(path, "static_reference", "empty file") from None
        for k in ("item", "id", "static_max", "static_min"):
            if k not in head:
                raise InputError(path, k, "missing column")
        col = {k: head.index(k) for k in head}
        for n, row in enumerate(reader, start=2):
            if not row:
                continue
            item = row[col["item"]].strip()
            if item not in rows:
                raise InputError(path, f"line {n}: item", f"expected 'member' or 'joint', got {item!r}")
            try:
                vals = [float(row[col["static_max"]]), float(row[col["static_min"]])]
                lim = row[col["arema_limit"]].strip() if "arema_limit" in col and col["arema_limit"] < len(row) else ""
                vals.append(float(lim) if lim else np.nan)
            except (ValueError, IndexError):
                raise InputError(path, f"line {n}", "static_max, static_min and arema_limit must be numbers") from None
            rows[item].append((row[col["id"]].strip(), *vals))
    m, j = rows["member"], rows["joint"]
    if not m and not j:
        raise InputError(path, "static_reference", "no member or joint rows")
    col = lambda r, i: np.array([x[i] for x in r], float)  # noqa: E731
    return StaticReference([x[0] for x in m], [x[0] for x in j], col(m, 1), col(m, 2), col(j, 1), col(j, 2), col(m, 3))


def levels(impact_gov, limit, warn_fraction):
    """OK / WARN / ERROR per member: ERROR above the AREMA limit, WARN above warn_fraction × limit.
    Undefined impacts (NaN) and unknown limits are OK."""
    g = np.nan_to_num(np.asarray(impact_gov, float), nan=-np.inf)
    lim = np.asarray(limit, float)
    out = np.zeros(g.shape, int)
    with np.errstate(invalid="ignore"):
        out[g > warn_fraction * lim] = WARN
        out[g > lim] = ERROR
    return out


class MonitorNode(Node):
    def __init__(self, node_name="monitor", **kwargs):
        kwargs.setdefault("start_parameter_services", False)
        super().__init__(node_name, **kwargs)
        from .bridge_node import declare
        d = lambda name, default, text, dyn=False: declare(self, name, default, text, dyn)  # noqa: E731
        scenario = d("scenario", "", "Scenario YAML: the static reference and AREMA limits come from its quasi-static pass.")
        speed = d("speed", "", "Train speed ('40 mph', or a number in m/s): only selects the case's set-up; "
                  "empty: the scenario's first.", True)
        ic = d("initial_condition", "", "Initial condition name (recorded in impact.csv); empty: the scenario's first.")
        ref_file = d("static_reference", "", "Static reference file (npz or CSV, see load_static_reference) for "
                     "measured responses; used instead of the scenario's static pass.")
        self.publish_every = d("publish_every", 1, "Publish ImpactEnvelope every this many steps (and always at the last).")
        self.rate = d("rate", 0.0, "If > 0: publish ImpactEnvelope at this rate in Hz of simulated time "
                      "(header stamps) instead of every publish_every steps.")
        self.warn_fraction = d("warn_fraction", 0.9, "WARN when a member's running impact exceeds this fraction "
                               "of its AREMA limit (ERROR above the limit).")
        self.output_dir = d("output_dir", "", "Directory for impact.csv at the end; empty: none.")
        self.n_steps = d("n_steps", 0, "Final step of the run; 0: BridgeModel.n_steps; -1: none (until SIGINT/SIGTERM).")
        self.exit_at_end = d("exit_at_end", True, "Stop (run() returns, main() exits) after the final step.")
        steam = d("arema_steam", False, "AREMA limits for steam locomotives (hammer blow) instead of diesel/electric.")
        self.wait_for_subscribers = d("wait_for_subscribers", 0, "Before taking responses, wait until impact_envelope "
                                      "and diagnostics have this many subscribers (e.g. 1 for the recorder), so "
                                      "none of their messages is lost; responses queue meanwhile.")
        self.match_timeout = d("match_timeout", 30.0, "Wall seconds to wait for those subscribers (then go on, warning).")
        if not 0 < self.warn_fraction <= 1:
            raise InputError("<parameter>", "warn_fraction", f"must be in (0, 1], got {self.warn_fraction}")
        if self.publish_every < 1:
            raise InputError("<parameter>", "publish_every", f"must be at least 1, got {self.publish_every}")
        if scenario:
            ref = static_reference_from_scenario(scenario, speed, ic, steam)
            if ref_file:
                measured = load_static_reference(ref_file).reorder(ref.member_ids, ref.joint_ids, ref_file)
                ref.member_max, ref.member_min = measured.member_max, measured.member_min
                ref.joint_max, ref.joint_min = measured.joint_max, measured.joint_min
        elif ref_file:
            ref = load_static_reference(ref_file)
        else:
            raise InputError("<parameter>", "scenario", "give a scenario (or a static_reference file) for the static reference")
        self.ref = ref
        self.final_step = None if self.n_steps < 0 else (self.n_steps or None)
        self.blocked = False
        self._reset()
        qos = topics.lockstep_qos()
        from bridge_sim_msgs.msg import BridgeModel, BridgeResponse, ImpactEnvelope
        from diagnostic_msgs.msg import DiagnosticArray
        self._Envelope, self._DiagArray = ImpactEnvelope, DiagnosticArray
        self.pub_env = self.create_publisher(ImpactEnvelope, topics.IMPACT_ENVELOPE, qos)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, topics.diagnostics_qos())
        # the model first: in one wake-up it is taken before the responses
        self.sub_model = self.create_subscription(BridgeModel, topics.BRIDGE_MODEL, self._on_model, topics.latched_qos())
        self.sub_resp = self.create_subscription(BridgeResponse, topics.BRIDGE_RESPONSE, self._on_response, qos)
        self.done = False
        self.error = None
        self.csv_path = None

    def _reset(self):
        r = self.ref
        self.members = ImpactMonitor(r.member_max, r.member_min)
        self.joints = ImpactMonitor(r.joint_max, r.joint_min)
        self.level = np.zeros(len(r.member_ids), int)
        self.step = None
        self.stamp = None
        self.t_ns = 0
        self._last_pub_ns = None
        self.published = 0
        self.ended = False

    # ------------------------------------------------------------ input
    def _on_model(self, msg):
        where = f"bridge_model ({msg.name})"
        try:
            if list(msg.member_ids) != self.ref.member_ids or list(msg.joint_ids) != self.ref.joint_ids:
                self.ref = self.ref.reorder(list(msg.member_ids), list(msg.joint_ids), where)
                self.get_logger().info("static reference reordered to the bridge model's member / joint order")
                if self.step is not None:
                    self.get_logger().warn("bridge model arrived after responses: envelopes restarted")
                self._reset()
        except InputError as e:
            self.blocked = True          # its responses cannot be mapped onto the reference
            self.fail(str(e))
            return
        if self.ref.member_kinds is None:
            self.ref.member_kinds = list(msg.member_kinds)
            self.ref.member_planes = list(msg.member_planes)
            self.ref.joint_planes = list(msg.joint_planes)
            self.ref.member_divisor = np.asarray(msg.member_area, float)
        if self.n_steps == 0:
            self.final_step = int(msg.n_steps)
        if self.final_step is not None and self.step is not None and self.step >= self.final_step:
            self.publish_envelope()          # the model came after the last response
            self.end()

    def _on_response(self, msg):
        if self.done or self.blocked:
            return
        defl, force = np.asarray(msg.joint_deflection, float), np.asarray(msg.member_force, float)
        nm, nj = len(self.ref.member_ids), len(self.ref.joint_ids)
        if force.size != nm or defl.size != nj:
            self.fail(f"BridgeResponse step {msg.step} has {force.size} member forces and {defl.size} joint "
                      f"deflections; the static reference has {nm} members and {nj} joints")
            return
        if self.step is not None and msg.step < self.step:
            self.get_logger().info(f"step {msg.step} after step {self.step}: a new run, envelopes restarted")
            self._reset()
        self.members.update(force)
        self.joints.update(defl)
        self.step, self.stamp = int(msg.step), msg.header.stamp
        self.t_ns = self.stamp.sec * 1_000_000_000 + self.stamp.nanosec
        final = self.final_step is not None and self.step >= self.final_step
        new = levels(self.members.impacts()[2], self.ref.member_limit, self.warn_fraction)
        if np.any(new > self.level):
            self.level = np.maximum(self.level, new)
            self.publish_diagnostics()
        if final or self._due():
            self.publish_envelope()
        if final:
            self.end()

    def _due(self):
        if self.rate > 0:
            if self._last_pub_ns is None or self.t_ns - self._last_pub_ns >= 1e9 / self.rate - 1:
                return True
            return False
        return self.step % self.publish_every == 0

    # ------------------------------------------------------------ output
    def envelope(self):
        """ImpactEnvelope of the current state."""
        import array
        m, j = self.members, self.joints
        mp, mn, _ = m.impacts()
        jp, jn, _ = j.impacts()
        e = self._Envelope()
        if self.stamp is not None:
            e.header.stamp = self.stamp
        e.step = self.step or 0
        vals = {"member_static_max": m.static_max, "member_static_min": m.static_min,
                "member_dynamic_max": m.dyn_max, "member_dynamic_min": m.dyn_min,
                "member_impact_positive": mp, "member_impact_negative": mn,
                "joint_static_max": j.static_max, "joint_static_min": j.static_min,
                "joint_dynamic_max": j.dyn_max, "joint_dynamic_min": j.dyn_min,
                "joint_impact_positive": jp, "joint_impact_negative": jn,
                "member_arema_limit": self.ref.member_limit}
        for k, v in vals.items():
            setattr(e, k, array.array("d", np.asarray(v, float).tobytes()))
        return e

    def publish_envelope(self):
        self.pub_env.publish(self.envelope())
        self._last_pub_ns = self.t_ns
        self.published += 1

    def diagnostics(self):
        """DiagnosticArray: a summary status, then one status per member at WARN or ERROR."""
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
        lvl_byte = {OK: DiagnosticStatus.OK, WARN: DiagnosticStatus.WARN, ERROR: DiagnosticStatus.ERROR}
        pos, neg, gov = self.members.impacts()
        hw = (self.get_namespace().rstrip("/") + "/" + self.get_name())
        n_err, n_warn = int(np.sum(self.level == ERROR)), int(np.sum(self.level == WARN))
        worst = int(self.level.max()) if self.level.size else OK
        if self.error:
            worst, text = ERROR, self.error
        elif n_err or n_warn:
            text = (f"{n_err} member(s) above the AREMA impact limit, {n_warn} above "
                    f"{self.warn_fraction:g} of it")
        else:
            text = "all impacts below the AREMA limits"
        summary = DiagnosticStatus(level=lvl_byte[worst], name=DIAG_NAME, message=text, hardware_id=hw)
        summary.values = [KeyValue(key="step", value=str(self.step)), KeyValue(key="errors", value=str(n_err)),
                          KeyValue(key="warnings", value=str(n_warn))]
        out = [summary]
        for i in np.nonzero(self.level > OK)[0]:
            lim = self.ref.member_limit[i]
            word = "above" if self.level[i] == ERROR else f"above {self.warn_fraction:g} of"
            st = DiagnosticStatus(level=lvl_byte[int(self.level[i])], name=f"{DIAG_NAME}: member {self.ref.member_ids[i]}",
                                  message=f"impact {gov[i]:.4f} {word} the AREMA limit {lim:.4f}", hardware_id=hw)
            st.values = [KeyValue(key=k, value=repr(float(v))) for k, v in
                         (("impact", gov[i]), ("impact_positive", pos[i]), ("impact_negative", neg[i]),
                          ("arema_limit", lim), ("ratio", gov[i] / lim))]
            st.values.append(KeyValue(key="step", value=str(self.step)))
            out.append(st)
        arr = self._DiagArray(status=out)
        if self.stamp is not None:
            arr.header.stamp = self.stamp
        return arr

    def publish_diagnostics(self):
        self.pub_diag.publish(self.diagnostics())

    def result(self):
        """The current state as an analysis.CaseResult (for results.write_impact_csv)."""
        from ..analysis import CaseResult
        r, m, j = self.ref, self.members, self.joints
        mp, mn, mg = m.impacts()
        jp, jn, jg = j.impacts()
        nm, nj = len(r.member_ids), len(r.joint_ids)
        return CaseResult(
            r.speed, r.speed_label or "measured", r.initial_condition or "-", float("nan"), int(self.step or 0),
            r.member_ids, r.member_kinds or ["member"] * nm, r.member_planes or [""] * nm, r.joint_ids,
            r.joint_planes or [""] * nj, r.member_divisor if r.member_divisor is not None else np.full(nm, np.nan),
            {"member_max": m.static_max, "member_min": m.static_min, "joint_max": j.static_max, "joint_min": j.static_min},
            {"member_max": m.dyn_max.copy(), "member_min": m.dyn_min.copy(), "joint_max": j.dyn_max.copy(),
             "joint_min": j.dyn_min.copy()},
            {"member_pos": mp, "member_neg": mn, "member_gov": mg, "joint_pos": jp, "joint_neg": jn, "joint_gov": jg},
            0, 0)

    def write_csv(self):
        """impact.csv in output_dir (the columns of bridge-sim run, units in the names)."""
        if not self.output_dir or self.step is None:
            return None
        from ..config import DEFAULT_UNITS
        from ..results import write_impact_csv
        out = Path(self.output_dir)
        out.mkdir(parents=True, exist_ok=True)
        units = dict(DEFAULT_UNITS)
        units.update(self.ref.units or SI_UNITS)
        self.csv_path = out / "impact.csv"
        write_impact_csv(self.csv_path, [self.result()], units, self.ref.girder, self.ref.member_limit)
        return self.csv_path

    # ------------------------------------------------------------ end
    def end(self):
        if self.ended:
            return
        self.ended = True
        self.publish_diagnostics()
        path = self.write_csv()
        self.get_logger().info(f"final step {self.step}: {self.published} envelopes published"
                               + (f", {path} written" if path else ""))
        if self.exit_at_end:
            self.done = True

    def fail(self, text):
        """Report a problem once (log and an ERROR diagnostic); the offending input is ignored."""
        if text == self.error:
            return
        self.error = text
        self.get_logger().error(text)
        self.publish_diagnostics()

    def close(self):
        """On shutdown: the CSV of what was seen, if the final step was not reached."""
        if not self.ended and self.step is not None:
            self.write_csv()
        self.done = True

    def wait_for_listeners(self, timeout=None):
        """Block until the publishers have ``wait_for_subscribers`` subscribers; False on timeout."""
        from .mcap_io import wait_until
        n = self.wait_for_subscribers
        if n <= 0:
            return True
        ok = wait_until(lambda: (self.pub_env.get_subscription_count() >= n and self.pub_diag.get_subscription_count() >= n)
                        or not self.context.ok(), self.match_timeout if timeout is None else timeout)
        if not ok:
            self.get_logger().warn(f"fewer than {n} subscribers on impact_envelope / diagnostics after "
                                   f"{self.match_timeout:g} s; going on")
        return bool(ok)

    def run(self, loop=None):
        from . import lockstep
        loop = loop or lockstep.Loop(self.context, [self])
        self.wait_for_listeners()
        try:
            loop.spin_until(lambda: self.done)
        finally:
            self.close()
        return self.error


def main(args=None):
    from .bridge_node import _wants_help, run_node
    if _wants_help(args, __doc__, "monitor_node"):
        return 0
    sys.exit(run_node(MonitorNode, "monitor_node", args, interrupt_code=0))


if __name__ == "__main__":
    main()
