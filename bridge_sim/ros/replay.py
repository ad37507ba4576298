"""`bridge-sim replay BAG --rate R`: republish a recording like ``ros2 bag play --clock``.

Messages go out in log-time order (log time = simulated time), paced so that log time advances
``rate`` times as fast as the wall clock (``--rate 0``: as fast as possible); before the
messages of each new log time, /clock carries that time, so nodes with use_sim_time follow the
recording. The recorded /clock is then not republished (``--no-clock`` replays the recorded
topics only, /clock included if it was recorded). Each topic is published with the QoS its
original publishers offered (channel metadata offered_qos_profiles): reliability and durability
as recorded, so latched topics (BridgeModel) are transient local again; volatile topics keep all
samples, so a slow subscriber (a monitor) still receives every step.
"""
import argparse
import sys
import time

from . import mcap_io

def _publisher_qos(profiles, latched_depth=1):
    """rosbag2's adapt_offer_to_recorded_offers, then: volatile -> keep all, transient local ->
    keep the last ``depth`` (at least one)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    if not profiles:
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    same = all((p["reliability"], p["durability"], p["deadline"], p["liveliness"], p["liveliness_lease_duration"])
               == (profiles[0]["reliability"], profiles[0]["durability"], profiles[0]["deadline"],
                   profiles[0]["liveliness"], profiles[0]["liveliness_lease_duration"]) for p in profiles)
    if not same:
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    q = mcap_io.qos_profile(profiles[0])
    if q.durability == DurabilityPolicy.TRANSIENT_LOCAL:
        q.history = HistoryPolicy.KEEP_LAST
        q.depth = max(profiles[0]["depth"] if profiles[0]["history"] == "keep_last" else 0, latched_depth)
    else:
        q.history, q.depth = HistoryPolicy.KEEP_ALL, 1000
    return q


def _select(reader, topics):
    if topics is None:
        return list(reader.topics)
    out = []
    for t in topics:
        name = t if t in reader.topics else "/" + t.lstrip("/")
        if name not in reader.topics:
            raise KeyError(f"topic {t!r} is not in the recording (topics: {', '.join(sorted(reader.topics))})")
        out.append(name)
    return out


class Replayer:
    """Publishers for a recording on one node; :meth:`play` sends it once."""

    def __init__(self, node, reader, topics=None, clock=True, clock_topic="/clock", remap=None):
        from rosgraph_msgs.msg import Clock
        self.node, self.reader = node, reader
        self.clock = clock
        names = _select(reader, topics)
        if clock:
            names = [n for n in names if n != clock_topic]
        self.names = names
        self.pubs = {}                       # recorded name -> publisher (on the remapped name)
        remap = dict(remap or {})
        for name in names:
            info = reader.topics[name]
            cls = mcap_io.message_class(info.type)
            self.pubs[name] = node.create_publisher(cls, remap.get(name, name), _publisher_qos(info.qos_profiles))
        self.clock_pub = None
        if clock:
            from . import topics as T
            rec = reader.topics.get(clock_topic)
            qos = _publisher_qos(rec.qos_profiles) if rec and rec.qos_profiles else T.clock_qos()
            self.clock_pub = node.create_publisher(Clock, clock_topic, qos)
            self._clock_msg = Clock()
        self.published = 0

    def wait_for(self, topics, timeout):
        """Block until each named topic's publisher has a subscriber (TimeoutError otherwise)."""
        pubs = {}
        by_name = {p.topic_name: p for p in self.pubs.values()}
        by_name.update(self.pubs)
        for t in topics:
            name = t if t in by_name else "/" + t.lstrip("/")
            if name not in by_name:
                raise KeyError(f"cannot wait for {t!r}: not replayed")
            pubs[name] = by_name[name]
        ok = mcap_io.wait_until(lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
                                or not self.node.context.ok(), timeout)
        missing = [n for n, p in pubs.items() if p.get_subscription_count() == 0]
        if missing or not ok:
            raise TimeoutError(f"no subscriber on {', '.join(missing)} within {timeout:g} s")

    def _publish(self, pub, data):
        # A keep-all reliable writer whose reader lags may refuse for a moment: retry, do not drop.
        for attempt in range(200):
            try:
                pub.publish(data)
                return
            except Exception:
                if attempt == 199 or not self.node.context.ok():
                    raise
                time.sleep(0.01)

    def play(self, rate=1.0, start_delay=0.0):
        """Send every message once; returns False if the context went down before the end."""
        if start_delay > 0:
            time.sleep(start_delay)
        t_wall0 = time.monotonic()
        t_log0 = None
        last_clock = None
        for rec in self.reader.messages(self.names, raw=True):
            if not self.node.context.ok():
                return False
            if t_log0 is None:
                t_log0 = rec.log_time
            if rate > 0:
                wait = t_wall0 + (rec.log_time - t_log0) / 1e9 / rate - time.monotonic()
                if wait > 0:
                    time.sleep(wait)
            if self.clock_pub is not None and rec.log_time != last_clock:
                self._clock_msg.clock.sec, self._clock_msg.clock.nanosec = divmod(rec.log_time, 1_000_000_000)
                self._publish(self.clock_pub, self._clock_msg)
                last_clock = rec.log_time
            self._publish(self.pubs[rec.topic], rec.data)
            self.published += 1
        return True

    def wait_acked(self, timeout):
        """Wait until reliable subscribers acknowledged everything (so exiting loses nothing)."""
        from rclpy.duration import Duration
        ok = True
        for p in list(self.pubs.values()) + ([self.clock_pub] if self.clock_pub else []):
            ok = p.wait_for_all_acked(Duration(seconds=timeout)) and ok
        return ok


def replay(bag_path, rate=1.0, topics=None, loop=False, clock=True, wait_for=(), wait_timeout=30.0,
           start_delay=0.0, context=None, node_name="replay", remap=None, ack_timeout=10.0):
    """Republish the recording at ``bag_path`` (an MCAP file or bag directory). ``rate``: speed-up
    of log time over wall time (0: as fast as possible); ``topics``: names to replay (default all);
    ``loop``: repeat until SIGINT/SIGTERM; ``wait_for``: topics that must have a subscriber before
    the first message; ``remap``: {recorded topic: topic to publish on}. Runs in ``context`` (an
    initialised rclpy Context) or a fresh one (domain from ROS_DOMAIN_ID).
    Returns the number of messages published (without /clock)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    if rate < 0:
        raise ValueError(f"rate must be >= 0, got {rate}")
    reader = mcap_io.BagReader(bag_path)
    own = context is None
    if own:
        context = Context()
        rclpy.init(context=context)
    node = Node(node_name, context=context, start_parameter_services=False)
    try:
        rp = Replayer(node, reader, topics, clock, remap=remap)
        if wait_for:
            rp.wait_for(wait_for, wait_timeout)
        while True:
            finished = rp.play(rate, start_delay)
            if not (loop and finished and context.ok()):
                break
        if context.ok():
            rp.wait_acked(ack_timeout)
        return rp.published
    finally:
        node.destroy_node()
        if own and context.ok():
            rclpy.shutdown(context=context)


def _parser():
    p = argparse.ArgumentParser(prog="bridge-sim replay", description=__doc__.split("\n\n")[0])
    p.add_argument("bag", help="MCAP file or rosbag2 bag directory")
    p.add_argument("--rate", type=float, default=1.0, help="speed-up of simulated over wall time; 0: as fast as possible")
    p.add_argument("--topics", nargs="+", help="replay only these topics")
    p.add_argument("--loop", action="store_true", help="repeat until interrupted")
    p.add_argument("--no-clock", action="store_true", help="do not publish /clock from the log times")
    p.add_argument("--wait-for", nargs="+", default=[], metavar="TOPIC",
                   help="wait until these topics have a subscriber before starting")
    p.add_argument("--wait-timeout", type=float, default=30.0, help="seconds to wait for --wait-for subscribers")
    p.add_argument("--delay", type=float, default=0.0, help="seconds to sleep before the first message")
    p.add_argument("--remap", nargs="+", default=[], metavar="FROM:=TO",
                   help="publish recorded topic FROM on TO (e.g. /bridge_response:=/line_4/bridge_response)")
    return p


def main(argv=None):
    args = _parser().parse_args(argv)
    remap = {}
    for r in args.remap:
        src, sep, dst = r.partition(":=")
        if not sep or not src or not dst:
            print(f"error: --remap: expected FROM:=TO, got {r!r}", file=sys.stderr)
            return 2
        remap[src] = dst
    try:
        n = replay(args.bag, args.rate, args.topics, args.loop, not args.no_clock, args.wait_for,
                   args.wait_timeout, args.delay, remap=remap)
    except (FileNotFoundError, KeyError, ValueError, TimeoutError, LookupError) as e:
        msg = e.args[0] if isinstance(e, KeyError) and e.args else e
        print(f"error: {args.bag}: {msg}", file=sys.stderr)
        return 2 if not isinstance(e, TimeoutError) else 1
    except KeyboardInterrupt:
        return 130
    print(f"replayed {n} messages from {args.bag}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
