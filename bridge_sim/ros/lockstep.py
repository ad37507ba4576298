"""Lockstep plumbing over rclpy: one ``rclpy.experimental.EventsExecutor`` per process.

Why this executor. An executor's per-spin overhead used to cost far more than DDS itself
(docs/ros.md), so the nodes blocked on rclpy's internal ``WaitSet`` instead. bench/lockstep.py's
"raw lockstep messages" rows drive the same raw messages (no physics, no node code) with that
wait-set loop, rclpy's ``SingleThreadedExecutor`` and its ``EventsExecutor``. On a quiet machine
(17 December 2026) the EventsExecutor came within 10 % of the wait-set loop with one vehicle
(3219 steps/s against 3261) and beat it with six (964 against 712, SingleThreadedExecutor 268), so
the private API went (issue 8). bench/lockstep.py keeps the old loop, in bench/waitset_loop.py,
as its "before" rows.

* :class:`Loop` runs the subscriptions, timers and services (parameter services, lifecycle
  services) of one or more nodes on one EventsExecutor: the bridge_sim nodes alone (one process
  each) or all of them composed in one process. ``ros2 param`` and a lifecycle manager are
  answered during a run, by the executor itself. It wakes at once on SIGINT/SIGTERM (the executor
  stops on rclpy's signal handlers; the context is then down).
* An exception raised by a node's callback stops the loop at once and is raised by
  :meth:`Loop.spin_once` as it was raised. (The executor itself would log it as FATAL with a
  traceback, then lose count of the messages still queued; the Loop catches it inside the callback
  instead, and drops what the executor still hands out in that spin.) A publish that fails (a
  peer or the graph went away: ``RCLError: Failed to publish``) becomes :class:`PublishError`,
  which the nodes report as a clean lockstep error. An exception in a service callback other than
  those is logged and the request goes unanswered: a service must not stop the node.
* :func:`wait_for_graph` blocks until a set of graph conditions hold (so many publishers or
  subscribers matched, named nodes present) and otherwise raises :class:`MatchTimeout` naming
  what is still missing.
"""
import functools
import time
import weakref

# RCLError is what rclpy raises from rcl (rcl_publish failing, ...); it is defined in rclpy's
# extension module and exported nowhere else.
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.service import Service
from rclpy.subscription import Subscription
from rclpy.task import Future
from rclpy.timer import Timer

# The longest a wait blocks before the loop re-checks the context and its deadlines (s). It costs
# nothing in the hot path: a wait returns as soon as a message arrives.
SLICE = 0.2
# While callbacks run one after another, spin_until's tick() runs at most this often (s): the
# ticks are deadline checks, and a composed run has one per node.
TICK = 0.01


class MatchTimeout(RuntimeError):
    """The graph did not reach the expected state in time; the message names what is missing."""


class PublishError(RuntimeError):
    """rclpy could not publish (RCLError from rcl_publish): the run cannot go on."""


def publish_error(e, node=None):
    """A PublishError naming the node, from rclpy's RCLError."""
    who = f"{node.get_namespace().rstrip('/')}/{node.get_name()}: " if node is not None else ""
    return PublishError(f"{who}{' '.join(str(e).split())} (a subscriber or the ROS graph went away)")


def _fatal(e):
    """Exceptions that end the run even from a service callback."""
    return isinstance(e, (PublishError, RCLError, KeyboardInterrupt))


class _Catch:
    """What a Loop's callback wrappers share with it during a spin: the future that ends the spin,
    what to check after every callback (``until``, ``tick``), and the first exception raised."""
    __slots__ = ("dispatching", "error", "future", "until", "tick", "ticked", "executor", "posted")

    def __init__(self):
        self.dispatching = False
        self.error = None
        self.future = self.until = self.tick = self.executor = None
        self.ticked = 0.0
        self.posted = False

    def stop(self):
        if self.future is not None:
            _complete(self.future)

    def fail(self, e):
        if self.error is None:
            self.error = e
        self.stop()

    def after(self):
        """After each callback: tick (every ``TICK`` s at most), and end the spin once ``until()``
        holds; without ``until`` (spin_once), end it once what was queued when the first callback
        ran is done."""
        try:
            if self.tick is not None and time.monotonic() - self.ticked > TICK:
                self.ticked = time.monotonic()
                self.tick()
            if self.until is not None:
                if self.until():
                    self.stop()
            elif not self.posted:
                self.posted = True
                self.executor.create_task(functools.partial(_complete, self.future))
        except BaseException as e:         # noqa: B902
            self.fail(e)


def _complete(future):
    """End the spin waiting on ``future`` (a stale one, of a spin already over, is harmless)."""
    if not future.done():
        future.set_result(None)


def _guarded(catch, callback, on_error=None):
    """``callback``, catching what it raises while the executor dispatches it (the Loop raises it
    after the spin). Outside a spin (a node's own drain, a test calling it) it runs as it is. Once
    a callback has failed, what the executor still dispatches in that spin is dropped: the run
    stops there. ``on_error(e)`` handles a non-fatal exception instead (services: log it)."""
    def call(*args):
        if not catch.dispatching:
            return callback(*args)
        if catch.error is not None:
            return None
        catch.dispatching = False          # nested calls (a drain inside a callback) run as they are
        try:
            result = callback(*args)
        except BaseException as e:         # noqa: B902 (KeyboardInterrupt too: raised after the spin)
            if on_error is None or _fatal(e):
                catch.fail(e)
            else:
                on_error(e)
            result = None
        else:
            catch.after()
        finally:
            catch.dispatching = True
        return result
    call.__wrapped__ = callback            # rclpy reads the callback's signature through this
    call.lockstep_catch = catch
    return call


def _unanswered_if_none(send_response):
    """A service's send_response that sends nothing for a request whose callback failed."""
    def send(response, header):
        if response is not None:
            send_response(response, header)
    send.lockstep_guarded = True
    return send


def _guard(catch, entity, logger):
    """Wrap the callback of a subscription, timer or service for the Loop sharing ``catch`` (once)."""
    cb = entity.callback
    if getattr(cb, "lockstep_catch", None) is catch:
        return
    cb = cb.__wrapped__ if hasattr(cb, "lockstep_catch") else cb       # another Loop's before
    if isinstance(entity, Service):
        name = entity.srv_name
        entity.callback = _guarded(catch, cb, lambda e: logger.error(f"service {name}: {type(e).__name__}: {e}"))
        if not getattr(entity.send_response, "lockstep_guarded", False):
            entity.send_response = _unanswered_if_none(entity.send_response)
    else:
        entity.callback = _guarded(catch, cb)


def _guard_node(catch, node):
    """Wrap every callback of ``node`` now, and those made later in its default callback group as
    they are made (before the executor hears of them: rclpy adds an entity to its group first)."""
    logger = node.get_logger()
    for entity in (*node.subscriptions, *node.timers, *node.services):
        _guard(catch, entity, logger)
    group = node.default_callback_group
    if getattr(group.add_entity, "lockstep_catch", None) is catch:
        return
    add = getattr(group.add_entity, "__wrapped__", group.add_entity)

    def add_entity(entity):
        add(entity)
        if isinstance(entity, (Subscription, Timer, Service)):
            _guard(catch, entity, logger)
    add_entity.__wrapped__, add_entity.lockstep_catch = add, catch
    group.add_entity = add_entity


class Loop:
    """The nodes' executor: an ``rclpy.experimental.EventsExecutor`` holding every node added.

    Subscription callbacks get each message taken (raw buffers with ``raw=True``); timers and
    services (parameters, lifecycle) are served by the same executor; clients and waitables too.
    Guard conditions are not (EventsExecutor refuses them; no bridge_sim node creates one).
    """

    # Callbacks are re-checked this often (s): those of entities made outside a node's default
    # callback group (none in bridge_sim) are wrapped then.
    REFRESH = 0.25

    def __init__(self, context, nodes=()):
        self.context = context
        self.nodes = []
        self._catch = _Catch()
        self._executor = EventsExecutor(context=context)
        # Released when the Loop goes (a node's own run() drops it): the executor holds the
        # entities' handles while it serves them.
        self._release = weakref.finalize(self, _shutdown, self._executor)
        self._guarded_at = time.monotonic()
        for node in nodes:
            self.add(node)

    def add(self, node):
        self.nodes.append(node)
        _guard_node(self._catch, node)
        self._executor.add_node(node)

    def close(self):
        """Stop serving the nodes (they can be destroyed after, or added to another Loop)."""
        self._release()

    def spin_once(self, timeout):
        """Wait up to ``timeout`` s for work, then do all of it (what is queued once the first
        callback has run). Returns False if the context is down."""
        return self._spin(timeout)

    def spin_until(self, done, timeout=None, tick=None):
        """Spin until ``done()`` is true. ``tick()`` runs every ``TICK`` s while callbacks run and
        after every ``SLICE`` s without any (deadline checks); ``timeout`` (s) bounds the whole wait. Returns True if
        ``done()``, False on timeout or shutdown. The executor dispatches callback after callback
        in between, without coming back here."""
        end = None if timeout is None else time.monotonic() + timeout
        while not done():
            left = SLICE if end is None else min(SLICE, end - time.monotonic())
            if left <= 0:
                return False
            if not self._spin(left, done, tick):
                return False
            if tick is not None:
                tick()
        return True

    def _spin(self, timeout, until=None, tick=None):
        if time.monotonic() - self._guarded_at > self.REFRESH:
            if not self.context.ok():
                return False
            for node in self.nodes:
                _guard_node(self._catch, node)
            self._guarded_at = time.monotonic()
        catch = self._catch
        catch.future, catch.until, catch.tick, catch.executor, catch.posted = Future(), until, tick, self._executor, False
        catch.dispatching = True
        try:
            self._executor.spin_until_future_complete(catch.future, timeout_sec=timeout)
        except ExternalShutdownException:
            return False
        except RCLError as e:              # from a callback not wrapped yet (the executor logged it)
            raise _translated(e) from None
        finally:
            catch.dispatching = False
            catch.future = catch.until = catch.tick = catch.executor = None
        if catch.error is not None:
            e, catch.error = catch.error, None
            raise _translated(e)
        return True


def _shutdown(executor):
    try:
        executor.shutdown(timeout_sec=5.0)
    except Exception:                      # the context is already down
        pass


def _translated(e):
    """A failed publish as PublishError; any other exception as it was."""
    if isinstance(e, RCLError) and "publish" in str(e).lower():
        return publish_error(e)
    return e


# ---------------------------------------------------------------- hot-path helpers
def raw_publisher_fn(publisher):
    """The C-level publish of already serialized CDR (bytes or bytearray) on an rclpy publisher."""
    return publisher.handle.publish_raw


# ---------------------------------------------------------------- graph matching
def _node_names(infos):
    return {(i.node_namespace.rstrip("/") + "/" + i.node_name) for i in infos}


def fq_name(namespace, name):
    return namespace.rstrip("/") + "/" + name


class Need:
    """One graph condition: ``count`` matched peers on an endpoint, and some named nodes there.

    kind: "subscribers" of a publisher, or "publishers" of a subscription.
    nodes: {fully qualified node name: description used in the error (e.g. "vehicle car_2")}.
    """

    def __init__(self, node, endpoint, kind, nodes=None, count=None, what=None):
        self.node, self.endpoint, self.kind = node, endpoint, kind
        self.nodes = dict(nodes or {})
        self.count = len(self.nodes) if count is None else count
        self.what = what

    def missing(self):
        """Descriptions of what is not there yet (empty when satisfied)."""
        topic = self.endpoint.topic_name
        if self.kind == "subscribers":
            seen = _node_names(self.node.get_subscriptions_info_by_topic(topic))
            matched = self.endpoint.get_subscription_count()
            role = "subscriber"
        else:
            seen = _node_names(self.node.get_publishers_info_by_topic(topic))
            matched = self.endpoint.get_publisher_count()
            role = "publisher"
        out = [f"{desc} (node {name}: no {role} on {topic})" for name, desc in self.nodes.items() if name not in seen]
        if not out and matched < self.count:
            out.append(f"{self.count - matched} of {self.count} {self.what or role + 's'} on {topic} "
                       f"not matched yet (seen: {', '.join(sorted(seen)) or 'none'})")
        return out


def wait_for_graph(context, needs, timeout, poll=0.02, spin=None, abort=None):
    """Block until every :class:`Need` is met; raise :class:`MatchTimeout` naming what is missing.
    Graph queries need no spinning, so this is safe to call with other nodes idle in the process.
    ``spin(poll)`` (e.g. a Loop's spin_once) serves the nodes meanwhile instead of sleeping (their
    services, diagnostics); ``abort()`` returning a text stops the wait with that text."""
    end = time.monotonic() + timeout
    while True:
        missing = [m for n in needs for m in n.missing()]
        if not missing:
            return
        if not context.ok():
            raise MatchTimeout("shut down while waiting for: " + "; ".join(missing))
        if time.monotonic() >= end:
            raise MatchTimeout(f"not matched within {timeout:g} s: " + "; ".join(missing))
        if spin is None:
            time.sleep(poll)
        else:
            spin(poll)
        why = abort() if abort is not None else None
        if why:
            raise MatchTimeout(why)
