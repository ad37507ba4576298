"""The wait-set loop bridge_sim's nodes ran on before issue 8: the "before" row of bench/lockstep.py.

bridge_sim.ros.lockstep.Loop now runs on rclpy.experimental.EventsExecutor. This is the loop it
replaced, kept here only so that bench/lockstep.py measures before and after in the same run: it
blocks on rclpy's internal wait set (``rclpy_implementation.WaitSet``) holding the nodes'
subscriptions, timers and a signal guard condition, takes every message until none is left, and
answers the services from a second wait set polled at most every 0.1 s. Same interface as
lockstep.Loop (spin_once, spin_until, add, close). Not used by bridge_sim itself.
"""
import time

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.signals import SignalHandlerGuardCondition

from bridge_sim.ros import lockstep


class WaitSetLoop:
    """The "before" loop: one wait set over every entity of some nodes.

    Subscription callbacks get each message taken (in arrival order, topic by topic); timers and
    guard conditions call their callbacks; services (parameters, lifecycle) are answered every
    ``SERVICE_PERIOD`` s at most. Clients and waitables are not served (the nodes create none).
    """

    # Entities are re-listed from the nodes this often (s): nodes may add subscriptions later.
    REFRESH = 0.25
    # Services are polled (a non-blocking wait of their own) at most this often (s).
    SERVICE_PERIOD = 0.1

    def __init__(self, context, nodes=()):
        self.context = context
        self.nodes = list(nodes)
        self._wake = SignalHandlerGuardCondition(context)
        self._ws = None
        self._counts = None
        self._listed = None
        self._listed_at = 0.0
        self._svc_ws = None
        self._svc_count = None
        self._served_at = 0.0

    def add(self, node):
        self.nodes.append(node)
        self._listed = None

    def close(self):
        try:
            self._wake.destroy()
        except Exception:               # context already shut down
            pass

    def _entities(self):
        subs, timers, guards, services = [], [], [], []
        for node in self.nodes:
            subs.extend(node.subscriptions)
            timers.extend(node.timers)
            guards.extend(node.guards)
            services.extend((s, node) for s in node.services)
        return subs, timers, guards, services

    def serve(self):
        """Answer every pending service request of the nodes (parameters, lifecycle) now."""
        self._served_at = time.monotonic()
        if self._listed is None:
            self._listed = self._entities()
        services = self._listed[3]
        if not services:
            return
        if len(services) != self._svc_count:
            self._svc_ws = _rclpy.WaitSet(0, 0, 0, 0, len(services), 0, self.context.handle)
            self._svc_count = len(services)
        ws = self._svc_ws
        ws.clear_entities()
        for s, _ in services:
            ws.add_service(s.handle)
        ws.wait(0)
        ready = ws.get_ready_entities("service")
        for s, node in services:
            if s.handle.pointer not in ready:
                continue
            while True:
                got = s.handle.service_take_request(s.srv_type.Request)
                if got is None or got[1] is None:
                    break
                request, header = got
                try:
                    response = s.callback(request, s.srv_type.Response())
                except (lockstep.PublishError, lockstep.RCLError, KeyboardInterrupt):
                    raise
                except Exception as e:       # a service must not stop the node: log, answer nothing
                    node.get_logger().error(f"service {s.srv_name}: {type(e).__name__}: {e}")
                    continue
                s.send_response(response, header)

    def spin_once(self, timeout):
        """Wait up to ``timeout`` s for work, then do all of it. Returns False if the context is down."""
        now = time.monotonic()
        if self._listed is None or now - self._listed_at > self.REFRESH:
            if not self.context.ok():
                return False
            self._listed, self._listed_at = self._entities(), now
        subs, timers, guards, _ = self._listed
        counts = (len(subs), len(guards) + 1, len(timers))
        if counts != self._counts:
            self._ws = _rclpy.WaitSet(counts[0], counts[1], counts[2], 0, 0, 0, self.context.handle)
            self._counts = counts
        ws = self._ws
        ws.clear_entities()
        for s in subs:
            ws.add_subscription(s.handle)
        for g in guards:
            ws.add_guard_condition(g.handle)
        ws.add_guard_condition(self._wake.handle)
        for t in timers:
            ws.add_timer(t.handle)
        ws.wait(max(0, int(timeout * 1e9)))
        subs_ready = ws.get_ready_entities("subscription")
        # The context can only have gone down with the signal guard fired or a timeout (and it is
        # re-checked at every refresh anyway).
        if not subs_ready and not self.context.ok():
            return False
        try:
            self._work(ws, subs, subs_ready, timers, guards)
        except lockstep.RCLError as e:
            if "publish" not in str(e).lower():
                raise
            raise lockstep.publish_error(e) from None
        if time.monotonic() - self._served_at > self.SERVICE_PERIOD:
            self.serve()
        return True

    @staticmethod
    def _work(ws, subs, subs_ready, timers, guards):
        if timers:
            ready = ws.get_ready_entities("timer")
            for t in timers:
                if t.handle.pointer in ready and t.handle.is_timer_ready():
                    t.handle.call_timer()
                    t.callback()
        if guards:
            ready = ws.get_ready_entities("guard_condition")
            for g in guards:
                if g.handle.pointer in ready and g.callback is not None:
                    g.callback()
        for s in subs:
            if s.handle.pointer in subs_ready:
                take, cb, mtype, raw = s.handle.take_message, s.callback, s.msg_type, s.raw
                while True:
                    got = take(mtype, raw)
                    if got is None:
                        break
                    cb(got[0])

    def spin_until(self, done, timeout=None, tick=None):
        """Spin until ``done()`` is true. ``tick()`` runs after every wake-up (deadline checks);
        ``timeout`` (s) bounds the whole wait. Returns True if ``done()``, False on timeout or shutdown."""
        end = None if timeout is None else time.monotonic() + timeout
        while not done():
            left = lockstep.SLICE if end is None else min(lockstep.SLICE, end - time.monotonic())
            if left <= 0:
                return False
            if not self.spin_once(left):
                return False
            if tick is not None:
                tick()
        return True
