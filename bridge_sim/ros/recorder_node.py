"""The recorder node: writes every topic of a run to MCAP (rosbag2 layout, see bag_writer).

It subscribes at start-up, so the bridge (which waits for the node ``recorder`` on
bridge_response) and the vehicles (which wait for a vehicle_state listener) lose nothing. Messages
are recorded as they arrive on the wire (raw CDR), once checked to be one CDR message of the
topic's type. Log time is the simulated time the recorder keeps: the header stamp of bridge_sim
messages and the value of /clock advance it, but only a stamp in 0 .. 2^63 - 1 ns and within
``stamp_tolerance`` of it (the first one sets it) is used; other types use their header stamp
under the same check. A message whose stamp fails it (no stamp, a wall-clock stamp, a negative
or absurd one) is logged at the node clock when ``use_sim_time`` is true, else at the recorder's
simulated time.

No single message stops the recorder: one it cannot record (not a CDR message of its type, or
anything else going wrong with it) is counted by topic and reason, logged (the first of each kind
at once, then a tally every few seconds), and reported at the end in the log and in the bag's
metadata (custom_data ``bridge_sim.not_recorded*``). Only a file that cannot be written stops it.

Each BridgeResponse ends a step: every ``flush_every`` steps the chunk is written to the file, so
a killed recorder leaves all steps but the one in progress readable (bag_reader.recover finishes
such a file). The run ends at BridgeResponse step == BridgeModel.n_steps (the first BridgeModel's,
or the parameter n_steps); the node then keeps recording until ``end_linger`` s pass without a
message and no peer is left publishing on its topics (the bridge and the vehicles exit only once
the recorder has acknowledged all they sent, so a message DDS is still repairing is not lost), or
at most ``end_timeout`` s without a message; then it closes the file (summary, footer,
metadata.yaml) and exits. SIGINT/SIGTERM close the file the same way.
"""
import signal
import sys
import time
from datetime import datetime

from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..errors import InputError
from . import bag_writer, cdr, messages, msgdefs, topics
from .managed import ManagedNode

IGNORED = {"/rosout", "/parameter_events"}
MALFORMED = "malformed"        # not one CDR message of the topic's type
TALLY_PERIOD = 5.0              # s between log lines tallying refused messages


def known_topics():
    """bridge_sim topics (relative names) -> (message class, the QoS their publishers offer)."""
    from bridge_sim_msgs.msg import (BridgeModel, BridgeResponse, CouplerState, ImpactEnvelope, MeasuredEnvelope,
                                     MeasuredValue, VehicleState, WheelContactForces, WheelKinematics)
    from diagnostic_msgs.msg import DiagnosticArray
    from rosgraph_msgs.msg import Clock
    from visualization_msgs.msg import MarkerArray
    lock = topics.lockstep_qos
    extra = {}
    try:                                 # tf2_msgs: from ROS, or built by scripts/build_msgs
        from tf2_msgs.msg import TFMessage
        extra[topics.TF_STATIC] = (TFMessage, topics.latched_qos)
    except ImportError:
        pass
    return {
        **extra,
        topics.MARKERS: (MarkerArray, lock),
        topics.MEASURED: (MeasuredValue, lock),
        topics.MEASURED_ENVELOPE: (MeasuredEnvelope, lock),
        topics.BRIDGE_MODEL: (BridgeModel, topics.latched_qos),
        topics.BRIDGE_RESPONSE: (BridgeResponse, lock),
        topics.WHEEL_KINEMATICS: (WheelKinematics, lock),
        topics.CONTACT_FORCES: (WheelContactForces, lock),
        topics.VEHICLE_STATE: (VehicleState, lock),
        topics.COUPLER_STATES: (CouplerState, lock),
        topics.IMPACT_ENVELOPE: (ImpactEnvelope, lock),
        topics.DIAGNOSTICS: (DiagnosticArray, topics.diagnostics_qos),
        topics.CLOCK: (Clock, topics.clock_qos),
    }


def recording_qos(offered):
    """What the recorder requests: the offer's reliability and durability, keeping everything."""
    return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000, reliability=offered.reliability,
                      durability=offered.durability)


def adapt_to_offers(profiles):
    """rosbag2's Rosbag2QoS::adapt_request_to_offers: reliable / transient local only if every
    publisher offers it (so the subscription matches all of them)."""
    rel = ReliabilityPolicy.RELIABLE if profiles and all(
        p.reliability == ReliabilityPolicy.RELIABLE for p in profiles) else ReliabilityPolicy.BEST_EFFORT
    dur = DurabilityPolicy.TRANSIENT_LOCAL if profiles and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles) else DurabilityPolicy.VOLATILE
    return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000, reliability=rel, durability=dur)


# At most this many messages are held until the run's simulated time is known (see _record).
EARLY_HOLD = 1000


class RecorderNode(ManagedNode):
    """The recorder, a managed node (managed.py): configure opens the bag, cleanup closes it.

    When the bridge of a live run fails (its ERROR diagnostics) or leaves the graph before the
    final step, the recorder finishes the bag with what it holds and exits 1."""

    DIAG_NAME = "bridge_sim: recorder"
    PUBLISHES_DIAGNOSTICS = False

    def __init__(self, node_name="recorder", **kwargs):
        super().__init__(node_name, **kwargs)
        self.done = False
        self.writer = None
        self._bridge_error = None          # (text, when) of the bridge's ERROR diagnostics, until the end
        self.autostart_now()

    def unconfigure(self):
        self.close()
        self.done = False

    def configure(self):
        from .bridge_node import declare
        d = lambda *a: declare(self, *a)  # noqa: E731
        output = d("output", "", "Where to record: a bag directory (<dir>/<dir>_0.mcap + metadata.yaml) or a "
                   "'*.mcap' file; empty: bridge_sim_<date>-<time> in the working directory.")
        names = d("topics", Parameter.Type.STRING_ARRAY,
                  "Topics to record, each 'name' or 'name:pkg/msg/Type' (relative names are in this node's "
                  "namespace); empty: every bridge_sim topic, /clock and diagnostics.")
        self.all_topics = d("all_topics", False, "Also record every other topic that appears in the graph "
                            "(except /rosout and /parameter_events), with QoS adapted to its publishers.")
        self.n_steps = d("n_steps", 0, "Step that ends the run (BridgeResponse.step); 0: BridgeModel.n_steps; "
                         "-1: record until SIGINT/SIGTERM.")
        self.end_linger = d("end_linger", 0.5, "After the final step, stop once this many wall-clock seconds "
                            "pass without a message and no peer still publishes on the recorded topics.")
        self.end_timeout = d("end_timeout", 10.0, "After the final step, stop after this many wall-clock seconds "
                             "without a message even if peers still publish (e.g. a replay left running).")
        self.flush_every = d("flush_every", 1, "Steps (BridgeResponse messages) per MCAP chunk: each finished "
                             "chunk is on disk, so a crash loses at most this many steps.")
        self.flush_period = d("flush_period", 0.5, "Also write pending messages at least this often (wall "
                              "seconds), e.g. for topics without BridgeResponse.")
        chunk_size = d("chunk_size", 1 << 20, "Largest MCAP chunk (bytes) before it is written anyway.")
        fsync = d("fsync", False, "fsync every chunk (survives power loss, not only a crash; slower).")
        overwrite = d("overwrite", False, "Replace an existing output.")
        self.stamp_tolerance = int(1e9 * d("stamp_tolerance", 60.0, "A header stamp further than this (s) from the "
                                           "run's simulated time (e.g. a node stamping with the wall clock) is not "
                                           "used as log time; the recorder's simulated time is."))
        bridge = d("bridge_node", "bridge", "Name of the bridge node of a live run (in this namespace): its failure "
                   "or its leaving the graph before the final step ends the recording (exit 1).")
        self.bridge_fq = self.get_namespace().rstrip("/") + "/" + bridge
        self.seen_bridge = False
        self._graph_at = 0.0
        if not output:
            output = datetime.now().strftime("bridge_sim_%Y_%m_%d-%H_%M_%S")
        self.output = output
        try:
            self.writer = bag_writer.McapWriter(output, chunk_size=chunk_size, flush_every=self.flush_every,
                                             fsync=fsync, overwrite=overwrite)
        except FileExistsError as e:
            raise InputError(output, "output", f"{e}; choose another output or set overwrite:=true") from None
        except OSError as e:
            raise InputError(output, "output", f"cannot write: {e.strerror or e}") from None
        self._known = known_topics()
        self._subs = {}                  # resolved name -> (subscription, class, offered qos)
        self._stamped = set()            # resolved names whose stamps are simulated time by contract
        self.sim_ns = 0                  # latest simulated time seen (ns)
        self._have_sim = False
        self._early = []                 # messages held until the run's simulated time is known
        self.final_step = None if self.n_steps < 0 else (self.n_steps or None)
        self.ended = False               # final step seen
        self.last_step = None            # of the latest BridgeResponse
        self._steps_unchecked = []       # BridgeResponse steps seen before the final step was known
        self.done = False                # file closed
        self.error = None
        self.not_recorded = {}           # (topic, reason kind) -> messages refused
        self.stamps_not_used = 0         # messages logged at the recorder's clock, their stamp failing the check
        self._tallied_at = time.monotonic()
        self._last_msg = time.monotonic()
        self._last_flush = time.monotonic()
        wall = RosClock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(0.05, self._tick, clock=wall)
        self._graph_timer = self.create_timer(0.5, self._discover, clock=wall) if self.all_topics else None
        self._wanted = {}                # resolved name -> (name as given, class or None: type from the graph)
        for entry in [e for e in (names or []) if e.strip()] or list(self._known):
            self._want(entry)
        self.resp_topic = self.resolve_topic_name(topics.BRIDGE_RESPONSE)
        self.model_topic = self.resolve_topic_name(topics.BRIDGE_MODEL)
        self.diag_topic = self.resolve_topic_name(topics.DIAGNOSTICS)
        self._subscribe_known()
        self.get_logger().info(f"recording {len(self._subs)} topics to {self.writer.path}")

    # ------------------------------------------------------------ topics
    def _want(self, entry):
        entry = entry.strip()
        if not entry:
            return
        name, _, tname = entry.partition(":")
        cls = None
        if tname:
            try:
                cls = msgdefs.message_class(tname)
            except (LookupError, ValueError) as e:
                raise InputError("<parameter>", "topics", f"{entry!r}: {e}") from None
        elif name in self._known:
            cls = self._known[name][0]
        self._wanted[self.resolve_topic_name(name)] = (name, cls)

    def _subscribe_known(self):
        for full, (name, cls) in self._wanted.items():
            if name in self._known and (cls is None or cls is self._known[name][0]):
                cls, qos = self._known[name]
                self._subscribe(full, cls, recording_qos(qos()), offered=qos())
                if cls.__module__.startswith("bridge_sim_msgs") or name == topics.CLOCK:
                    self._stamped.add(full)
            elif cls is not None:
                self._subscribe_adapted(full, cls)
        # topics given without a known type are subscribed once a publisher shows their type
        if any(full not in self._subs for full in self._wanted):
            self._graph_timer = self._graph_timer or self.create_timer(
                0.2, self._discover, clock=RosClock(clock_type=ClockType.STEADY_TIME))

    def _subscribe(self, full, cls, qos, offered=None):
        sub = self.create_subscription(cls, full, lambda data, t=full: self._on_message(t, data), qos, raw=True)
        self._subs[full] = (sub, cls, offered)

    def _subscribe_adapted(self, full, cls):
        infos = self.get_publishers_info_by_topic(full)
        if not infos:
            return False
        self._subscribe(full, cls, adapt_to_offers([i.qos_profile for i in infos]))
        return True

    def _discover(self):
        for full, types in self.get_topic_names_and_types():
            if full in self._subs or full in IGNORED or not types:
                continue
            if full not in self._wanted and not self.all_topics:
                continue
            cls = self._wanted.get(full, (None, None))[1]
            if cls is None:
                try:
                    cls = msgdefs.message_class(types[0])
                except LookupError as e:
                    self.get_logger().warn(f"not recording {full}: {e}")
                    self._wanted.pop(full, None)
                    continue
            if self._subscribe_adapted(full, cls):
                self.get_logger().info(f"recording {full} ({types[0]})")

    # ------------------------------------------------------------ messages
    def _register(self, full, cls, offered):
        infos = self.get_publishers_info_by_topic(full)
        if infos:
            profiles = [i.qos_profile for i in infos]
            thash = str(infos[0].topic_type_hash)
        else:
            profiles = [offered] if offered is not None else []
            thash = None
        if thash is not None and not thash.startswith("RIHS"):
            thash = None
        self.writer.add_topic(full, cls, profiles, type_hash_=thash)

    def _on_message(self, full, data):
        if self.done:
            return
        self._guarded(full, self._record, full, data)
        if self._early and self._have_sim:
            self._write_early()

    def _guarded(self, full, record, *args):
        """Run ``record(*args)`` for one message on ``full``. A fault of that message is counted
        against it alone and recording goes on; a fault of the file ends the recording."""
        try:
            record(*args)
        except OSError as e:                        # the file itself: nothing more can be recorded
            if self.done:                           # already closing: the caller reports it
                raise
            self.fail(f"cannot write to {self.writer.path}: {e}")
        except Exception as e:                      # this message only: count it, keep recording
            kind = MALFORMED if isinstance(e, bag_writer.NotCdr) else type(e).__name__
            self._refuse(full, kind, str(e))

    def _record(self, full, data):
        _, cls, offered = self._subs[full]
        if full not in self.writer.topics:
            self._register(full, cls, offered)
        if not self._have_sim and full not in self._stamped and len(self._early) < EARLY_HOLD:
            # Its stamp can be checked only against the run's simulated time, which no message has
            # given yet (messages arrive in wire order, not topic order): hold it until one does.
            self._early.append((full, data, cls))
        else:
            self._write(full, data, cls)
        self._last_msg = time.monotonic()
        if full == self.model_topic and self.n_steps == 0 and self.final_step is None:
            self.final_step = int(cdr.decode(data, cls).n_steps)      # the run's own model: the first one
            # Responses that came first (messages taken before this node's executor ran are handed
            # out subscription by subscription, not in arrival order) are judged only now: one with
            # a step beyond the run's final step must not end the recording.
            valid = [k for k in self._steps_unchecked if 0 <= k <= self.final_step]
            self.last_step = valid[-1] if valid else None
            self._steps_unchecked = []
        elif full == self.resp_topic:
            step = int(messages.decode(data, cls).step)               # the step only: no rclpy deserialization
            if self.final_step is None:
                if len(self._steps_unchecked) < EARLY_HOLD:
                    self._steps_unchecked.append(step)
                self.last_step = step
            elif 0 <= step <= self.final_step:
                self.last_step = step
            self.writer.end_step()
            self._last_flush = time.monotonic()
        elif full == self.diag_topic and not self.ended:
            self._check_bridge(data, cls)
        if (not self.ended and self.final_step is not None and self.last_step is not None
                and self.last_step >= self.final_step):
            self.ended = True
            self.get_logger().info(f"final step {self.last_step} recorded; closing after {self.end_linger:g} s of quiet "
                                   f"once the run's nodes are gone (at most {self.end_timeout:g} s of quiet)")

    def _write(self, full, data, cls):
        self.writer.write(full, data, log_time=self._log_time(full, data, cls))

    def _write_early(self):
        """Write the held messages, each on its own: a malformed one is counted against its own
        topic, and the others are still written."""
        early, self._early = self._early, []
        for full, data, cls in early:
            self._guarded(full, self._write, full, data, cls)
            if self.writer.closed:                  # the file failed: nothing more can be written
                break

    def _log_time(self, full, data, cls):
        """The message's stamp if it passes the check (see the module docstring), else the recorder's
        clock. Stamps of bridge_sim types and /clock that pass advance the simulated time."""
        t = msgdefs.stamp_ns_cdr(data, cls) if len(data) >= 12 else None
        stamped = full in self._stamped
        ok = t is not None and 0 <= t <= bag_writer.MAX_TIME_NS and (
            abs(t - self.sim_ns) <= self.stamp_tolerance if self._have_sim else stamped)
        if ok and stamped:
            self.sim_ns = max(self.sim_ns, t)
            self._have_sim = True
        if ok:
            return t
        if t is not None or stamped:
            self.stamps_not_used += 1
        return self._now_ns()

    def _refuse(self, full, kind, text):
        key = (full, kind)
        n = self.not_recorded.get(key, 0) + 1
        self.not_recorded[key] = n
        if n == 1:
            self.get_logger().warn(f"not recording a message on {full} ({kind}): {text[:200]}; counting them")
        now = time.monotonic()
        if now - self._tallied_at >= TALLY_PERIOD:
            self._tallied_at = now
            self.get_logger().warn("not recorded so far: " + self.refused_text())

    def refused_text(self):
        """'N (topic: n reason, ...)' of the messages not recorded; '0' if none."""
        total = sum(self.not_recorded.values())
        parts = [f"{t}: {n} {k}" for (t, k), n in sorted(self.not_recorded.items())]
        return f"{total}" + (f" ({', '.join(parts)})" if parts else "")

    def _check_bridge(self, data, cls):
        """The bridge's ERROR diagnostics end the recording (the bag is finished, exit 1)."""
        from diagnostic_msgs.msg import DiagnosticStatus
        from rclpy.serialization import deserialize_message
        try:
            msg = deserialize_message(data, cls)
        except Exception:                  # not ours to judge: it is recorded as it came
            return
        for st in msg.status:
            if (st.hardware_id == self.bridge_fq and st.name == "bridge_sim: lockstep"
                    and st.level == DiagnosticStatus.ERROR):
                # The bridge's last responses, on another topic, may still be on their way (a lost
                # sample is repaired at the writer's next heartbeat, up to 3 s): keep recording until
                # the bridge has left (it flushes its responses first), then end (_tick).
                if self._bridge_error is None:
                    self._bridge_error = (f"the bridge failed: {st.message}", time.monotonic())
                return

    def _end_after_bridge_error(self, now):
        """After the bridge's ERROR: end once its response writer is gone (all it sent is then
        acknowledged or lost with it) or end_timeout s have passed, with what DDS has delivered."""
        since = self._bridge_error[1]
        resp = self._subs.get(self.resp_topic)
        if resp is not None and resp[0].get_publisher_count() > 0 and now - since < self.end_timeout:
            return
        self.drain()
        self._fail_on_bridge_error()

    def _fail_on_bridge_error(self):
        if self._bridge_error is not None and not self.done:
            self.fail(f"{self._bridge_error[0]} (recorded up to step {self.last_step})")

    def _watch_bridge(self, now):
        """The bridge leaving the graph before the final step ends the recording too."""
        if self.ended or self.n_steps < 0 or now - self._graph_at < 0.25:
            return
        self._graph_at = now
        names = {i.node_namespace.rstrip("/") + "/" + i.node_name
                 for i in self.get_publishers_info_by_topic(self.resp_topic)}
        if self.bridge_fq in names:
            self.seen_bridge = True
        elif self.seen_bridge:
            self.drain()                   # what DDS has delivered belongs in the bag (the final step, maybe)
            if not self.ended and not self.done:
                why = "" if self.final_step is not None else (
                    f"; no {self.model_topic} came, so the final step was not known (set n_steps to give it)")
                self.fail(f"the bridge left the graph before the final step (recorded up to step {self.last_step}){why}")

    def _now_ns(self):
        if self.get_parameter("use_sim_time").value:
            ns = self.get_clock().now().nanoseconds
            if ns > 0:
                return ns
        return self.sim_ns

    def _tick(self):
        if self.done:
            return
        now = time.monotonic()
        if self.writer.pending and now - self._last_flush >= self.flush_period:
            self.writer.flush()
            self._last_flush = now
        if self._bridge_error is not None:
            self._end_after_bridge_error(now)
            return
        self._watch_bridge(now)
        if self.done:
            return
        if self.ended:
            quiet = now - self._last_msg
            if (quiet >= self.end_linger and not self._peers_publishing()) or quiet >= self.end_timeout:
                self.close()

    def _peers_publishing(self):
        """Whether any writer is still matched on a recorded topic. Reliable writers that are still
        repairing a lost sample hold back everything after it; the run's nodes leave only once all
        they sent is acknowledged, so their leaving means nothing more is on its way."""
        return any(sub.get_publisher_count() > 0 for sub, _, _ in self._subs.values())

    # ------------------------------------------------------------ end
    def fail(self, text):
        self.error = text
        self.get_logger().error(text)
        self.close()

    def close(self):
        """Finish the file (summary, footer, metadata.yaml). Signals are held off meanwhile, so a second
        Ctrl-C cannot leave it half-written."""
        if self.done or self.writer is None:
            return
        self.done = True
        held = {}
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                held[sig] = signal.signal(sig, signal.SIG_IGN)
            except ValueError:          # not the main thread: nothing to hold off
                pass
        try:
            self._write_early()
        except Exception as e:          # nothing may keep the bag from closing
            self.get_logger().error(f"held messages not recorded: {type(e).__name__}: {e}")
        c = self.writer.custom_data
        c["bridge_sim.not_recorded"] = str(sum(self.not_recorded.values()))
        for (t, k), n in sorted(self.not_recorded.items()):
            c[f"bridge_sim.not_recorded.{t}.{k}"] = str(n)
        c["bridge_sim.stamps_not_used"] = str(self.stamps_not_used)
        try:
            self.writer.close()
        finally:
            for sig, h in held.items():
                signal.signal(sig, h)
        text = f"closed {self.writer.path}: {self.writer.count} messages"
        if self.not_recorded:
            text += f"; not recorded: {self.refused_text()}"
        if self.stamps_not_used:
            text += f"; {self.stamps_not_used} logged at the recorder's clock (stamp failed the check)"
        if self.context.ok():
            (self.get_logger().warn if self.not_recorded else self.get_logger().info)(text)
        else:                           # after SIGINT/SIGTERM rosout is gone: plain stderr
            print(f"[{self.get_name()}] {text}", file=sys.stderr)

    def run(self, loop=None):
        """Record until the run ends, a signal, or an error; the file is always closed."""
        from . import lockstep
        loop = loop or lockstep.Loop(self.context, [self])
        try:
            if self.wait_active(loop):
                loop.spin_until(lambda: self.done)
        finally:
            if self.writer is not None:
                self.finish()
        return self.error

    def finish(self):
        """Write what the subscriptions already hold, then close. After SIGINT the context is down,
        but messages DDS has delivered (and acknowledged to their writers) can still be taken:
        they belong in the file."""
        for full, (sub, _, _) in list(self._subs.items()):
            take = sub.handle.take_message
            while not self.done:
                try:
                    got = take(sub.msg_type, True)
                except Exception:                 # the subscription is gone: nothing more to take
                    break
                if got is None:
                    break
                self._on_message(full, got[0])
        self._fail_on_bridge_error()
        self.close()


def main(args=None):
    from .bridge_node import _wants_help, run_node
    if _wants_help(args, __doc__, "recorder_node", '[-p output:=DIR_OR_FILE.mcap] [-p topics:="[a, b]"]'):
        return 0
    sys.exit(run_node(RecorderNode, "recorder_node", args, interrupt_code=0))


if __name__ == "__main__":
    main()
