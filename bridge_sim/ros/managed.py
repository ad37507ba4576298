"""Managed (lifecycle) nodes: what every bridge_sim node shares about starting, refusing and stopping.

Each node is an ``rclpy.lifecycle.LifecycleNode`` (the lifecycle services ``<node>/change_state``,
``get_state``, ... are answered by the node's own :class:`lockstep.Loop`, as are its parameter
services):

* configure: :meth:`configure` of the node: load the scenario, build the components, create the
  endpoints and warm the compiled kernels (:meth:`warm`), so that nothing compiles inside a step;
  a refusal (bad input) leaves the node unconfigured, is published on ``diagnostics`` (ERROR,
  ``hardware_id`` the node's full name) and is what configure answers;
* activate: the lockstep may start (:attr:`active`); deactivate holds it (the bridge requests no
  further step, a vehicle answers none) until activated again; a vehicle does not count its
  wall-clock step timeout while the bridge reports itself inactive (:class:`PeerLifecycle`);
* cleanup: back to unconfigured (:meth:`unconfigure`); shutdown: the node's run ends.

The parameter ``autostart`` (default true) makes the node configure and activate itself at
start-up, which is the plain ``ros2 run`` behaviour; with ``autostart:=false`` a lifecycle manager
(or ``ros2 lifecycle set``) drives it.
"""
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

from ..errors import InputError
from . import topics

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE


# An empty string array as a parameter value: rcl cannot type an empty YAML list, so `[]` cannot be
# written in a params file or after -p, and a parameter left unset (NOT_SET) is dumped by
# `ros2 param dump` as `null`, which reads back as the string 'null'. A string array declared
# without a default is declared as [''] instead, and [''] reads as "not given" (None).
UNSET_STRINGS = [""]


def declare(node, name, default, description, dynamic=False):
    """Declare a read-only parameter with its description; returns its value (declared once:
    a second configure after cleanup reads the same parameter). A string array given as
    ``Parameter.Type.STRING_ARRAY`` (no default) is declared as [''] and read as None when
    nothing else is given (UNSET_STRINGS), so that ``ros2 param dump`` writes it back loadable."""
    from rclpy.parameter import Parameter
    if node.has_parameter(name):
        value = node.get_parameter_or(name).value          # a typed parameter never set: None
    else:
        if default is Parameter.Type.STRING_ARRAY:
            default = list(UNSET_STRINGS)
        desc = ParameterDescriptor(description=description, read_only=True, dynamic_typing=dynamic)
        value = node.declare_parameter(name, default, desc).value
    return None if value == UNSET_STRINGS else value


def index_from_params_files(stem, key, cli_args=None):
    """The k of the one node ``.../<stem><k>`` that the ``--params-file`` files of ``cli_args`` and
    of the process's command line give parameters for, with ``key`` == k among them; None if none
    or several. A node whose name carries an index (vehicle_<k>) so finds it in the file
    ``ros2 param dump /vehicle_<k>`` wrote, which is keyed by that name (rcl applies a file's
    entries only to the node of that name)."""
    import sys

    import yaml
    argv = list(cli_args or []) + sys.argv[1:]
    found = set()
    for i, a in enumerate(argv[:-1]):
        if a != "--params-file":
            continue
        try:
            with open(argv[i + 1]) as fh:
                doc = yaml.safe_load(fh)
        except (OSError, yaml.YAMLError):
            continue                       # rcl reports an unreadable file itself
        for name, body in (doc or {}).items() if isinstance(doc, dict) else ():
            last = str(name).rstrip("/").rsplit("/", 1)[-1]
            params = body.get("ros__parameters", {}) if isinstance(body, dict) else {}
            if last.startswith(stem) and last[len(stem):].isdigit() and params.get(key) == int(last[len(stem):]):
                found.add(int(last[len(stem):]))
    return found.pop() if len(found) == 1 else None


def fq(node):
    return node.get_namespace().rstrip("/") + "/" + node.get_name()


def stamp_of(node):
    """The simulated time of the node's latest step as a Time message (diagnostics are in sim time)."""
    from builtin_interfaces.msg import Time
    dt, step = getattr(node, "dt", None), getattr(node, "step", None)
    t = Time()
    if dt and step:
        t.sec, t.nanosec = divmod(int(round(step * dt * 1e9)), 1_000_000_000)
    return t


class PeerLifecycle:
    """A peer's lifecycle state as it reports it: its ``<peer>/transition_event`` (lifecycle_msgs/
    TransitionEvent, published by every rclpy/rclcpp lifecycle node on each transition).
    :attr:`active` is true until the peer reports a transition to anything but active (a peer
    that autostarted went active before anyone listened); a node waiting on that peer does not
    count time while it is false (docs/ros.md, "Managed nodes")."""

    def __init__(self, node, peer):
        from lifecycle_msgs.msg import TransitionEvent
        self.active = True
        # rcl_lifecycle's publisher: reliable, keep last 10, volatile (rmw_qos_profile_default)
        self.sub = node.create_subscription(TransitionEvent, f"{peer}/transition_event", self._on_event, 10)

    def _on_event(self, msg):
        from lifecycle_msgs.msg import State
        self.active = msg.goal_state.id == State.PRIMARY_STATE_ACTIVE


class ManagedNode(LifecycleNode):
    """Base of the bridge_sim nodes. Subclasses give configure(), and may give unconfigure(), warm()."""

    DIAG_NAME = "bridge_sim"
    PUBLISHES_DIAGNOSTICS = True

    def __init__(self, node_name, **kwargs):
        super().__init__(node_name, **kwargs)
        self.autostart = declare(self, "autostart", True, "Configure and activate at start-up (plain ros2 run); "
                                 "false: wait for a lifecycle manager (change_state).")
        self.active = False
        self.configured = False
        self.refusal = None            # the InputError of the last failed configure
        self.crash = None              # any other exception of the last failed configure
        self.refusal_listener = None   # full name of the node a refusal is for (waited for), or any
        self.refusal_wait = 1.0        # s to wait for that listener
        self.done = False
        self.error = None
        # The recorder publishes none (its own writer would count as a peer on a recorded topic).
        self.pub_diag = self.diag_publisher() if self.PUBLISHES_DIAGNOSTICS else None

    def diag_publisher(self):
        if getattr(self, "pub_diag", None) is None:
            self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, topics.diagnostics_qos())
        return self.pub_diag

    def autostart_now(self):
        """At the end of the subclass's __init__: configure and activate when autostart is on; a
        refusal is raised (run_node prints it, exit 2)."""
        if not self.autostart:
            return
        self.trigger_configure()
        if self.refusal is not None:
            raise self.refusal
        if self.crash is not None:         # an unexpected error in configure: raised as it was
            raise self.crash
        self.trigger_activate()

    # ------------------------------------------------------------ transitions
    def _entities(self):
        return {"publisher": list(self.publishers), "subscription": list(self.subscriptions),
                "timer": list(self.timers)}

    def on_configure(self, state):
        before = self._entities()
        try:
            self.configure()
            self.warm()
        except InputError as e:
            self.refusal = e
            self.refuse(str(e))
            self._destroy_since(before)
            return FAILURE
        except Exception as e:             # rclpy would swallow it: say what it was, keep it for autostart
            self.crash = e
            self.get_logger().error(f"configure failed: {type(e).__name__}: {e}")
            self._destroy_since(before)
            raise
        self._made = before
        self.refusal = None
        self.configured = True
        return SUCCESS

    def _destroy_since(self, before):
        """Destroy the endpoints and timers made since `before` (what configure made)."""
        now = self._entities()
        for kind, items in now.items():
            old = {id(x) for x in before[kind]}
            for x in items:
                if id(x) not in old:
                    getattr(self, f"destroy_{kind}")(x)

    def on_activate(self, state):
        self.active = True
        self.activated()
        return SUCCESS

    def on_deactivate(self, state):
        self.active = False
        self.deactivated()
        return SUCCESS

    def on_cleanup(self, state):
        self.unconfigure()
        self._destroy_since(getattr(self, "_made", self._entities()))
        self.configured = False
        return SUCCESS

    def on_shutdown(self, state):
        self.active = False
        self.done = True
        return SUCCESS

    def on_error(self, state):
        return SUCCESS

    def configure(self):
        raise NotImplementedError

    def unconfigure(self):
        """Undo configure (cleanup)."""

    def warm(self):
        """Run the node's hot path once on copies, so numba compiles (or loads) every kernel now."""

    def activated(self):
        """Called on activate."""

    def deactivated(self):
        """Called on deactivate."""

    def wait_active(self, loop):
        """Serve the services until activated (or shut down / done); False if it never was."""
        loop.spin_until(lambda: self.active or self.done or not self.context.ok())
        return self.active

    def drain(self):
        """Take and handle every message DDS has delivered to this node's subscriptions (before
        judging that a peer left too early: its last messages may be acknowledged but not taken)."""
        for sub in list(self.subscriptions):
            while not self.done:
                try:
                    got = sub.handle.take_message(sub.msg_type, sub.raw)
                except Exception:            # the subscription is gone
                    break
                if got is None:
                    break
                sub.callback(got[0])

    def flush(self, publishers, timeout):
        """Wait until every subscriber has acknowledged what each of ``publishers`` sent, each
        for up to its ``timeout`` s (one for all, or one each) from now, all at once (so a stuck
        subscriber costs the longest wait, not their sum); warn for each not acknowledged. A node
        exits only after this: a sample lost on the way is repaired at the writer's next heartbeat
        (Fast DDS: up to 3 s later), and a writer that has gone repairs nothing. Returns True if
        all were acknowledged."""
        from rclpy.duration import Duration
        if not isinstance(timeout, (tuple, list)):
            timeout = (timeout,) * len(publishers)
        t0 = time.monotonic()
        waiting = [(pub, wait) for pub, wait in zip(publishers, timeout) if pub is not None]
        poll = Duration(seconds=0.02)
        ok = True
        while waiting:
            still = []
            for pub, wait in waiting:
                if pub.wait_for_all_acked(poll):
                    continue
                if time.monotonic() - t0 < wait:
                    still.append((pub, wait))
                else:
                    ok = False
                    self.get_logger().warn(f"{pub.topic_name}: not every subscriber acknowledged the last messages "
                                           f"within {wait:g} s")
            waiting = still
        return ok

    # ------------------------------------------------------------ refusals
    def publish_status(self, level, message, values=None):
        self.diag_publisher()
        st = DiagnosticStatus(level=level, name=f"{self.DIAG_NAME}", message=message, hardware_id=fq(self))
        st.values = [KeyValue(key=k, value=str(v)) for k, v in (values or {}).items()]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = stamp_of(self)
        self.pub_diag.publish(arr)

    def refuse(self, text):
        """Tell the graph (diagnostics, ERROR) why this node cannot run; waits up to
        ``refusal_wait`` s for a listener (``refusal_listener``, else any) and for it to acknowledge,
        so the refusal is not lost by exiting. With autostart the caller prints the one-line error."""
        from rclpy.duration import Duration
        self.diag_publisher()
        if not self.autostart:
            self.get_logger().error(text)
        end = time.monotonic() + self.refusal_wait

        def heard():
            if self.refusal_listener is None:
                return self.pub_diag.get_subscription_count() > 0
            infos = self.get_subscriptions_info_by_topic(self.pub_diag.topic_name)
            return any(i.node_namespace.rstrip("/") + "/" + i.node_name == self.refusal_listener for i in infos)
        while not heard() and time.monotonic() < end and self.context.ok():
            time.sleep(0.02)
        self.publish_status(DiagnosticStatus.ERROR, text, {"error": text})
        self.pub_diag.wait_for_all_acked(Duration(seconds=max(0.1, end - time.monotonic())))
