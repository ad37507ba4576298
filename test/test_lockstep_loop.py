"""lockstep.Loop on rclpy's EventsExecutor (issue 8): no private rclpy API left in bridge_sim, what a
callback raises comes out of spin_once (and nothing else reports it), a failing service does not
stop the loop, and a signal wakes a waiting loop."""
import ast
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from bridge_sim.ros import launcher

REPO = Path(__file__).resolve().parents[1]
PRIVATE = ("rclpy.impl", "implementation_singleton", "rclpy_implementation")


def private_rclpy_imports(path):
    """The import statements of a Python file that name rclpy's implementation singleton."""
    found = []
    for node in ast.walk(ast.parse(Path(path).read_text(), str(path))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""] + [a.name for a in node.names]
        else:
            continue
        if any(p in n for n in names for p in PRIVATE):
            found.append(f"{path}:{node.lineno}")
    return found


def test_no_module_of_bridge_sim_imports_rclpys_implementation():
    files = sorted((REPO / "bridge_sim").rglob("*.py"))
    assert len(files) > 30
    assert [f for p in files for f in private_rclpy_imports(p)] == []
    # the check does see such an import: the wait-set loop kept for the bench has one
    assert len(private_rclpy_imports(REPO / "bench" / "waitset_loop.py")) == 1


@pytest.fixture
def ros():
    """An rclpy context on a leased domain, and a factory of nodes on it."""
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    lease = launcher.DomainLease()
    ctx = Context()
    rclpy.init(context=ctx, domain_id=lease.domain_id)
    nodes = []

    def node(name):
        nodes.append(Node(name, context=ctx))
        return nodes[-1]
    try:
        yield ctx, node, lease.domain_id
    finally:
        for n in nodes:
            n.destroy_node()
        ctx.shutdown()
        lease.close()


def _matched(pub, n=1):
    end = time.monotonic() + 20
    while pub.get_subscription_count() < n and time.monotonic() < end:
        time.sleep(0.02)
    assert pub.get_subscription_count() >= n


def test_a_callback_exception_comes_out_of_spin_once_and_is_logged_by_nobody(ros, capfd):
    from std_msgs.msg import Int32

    from bridge_sim.ros import lockstep
    ctx, make, _ = ros
    node = make("raises")
    loop = lockstep.Loop(ctx, [node])
    handled = []

    def cb(msg):
        handled.append(msg.data)
        if msg.data == 1:
            raise ValueError("bad step 1")
    node.create_subscription(Int32, "steps", cb, 10)       # made after the node joined the loop
    pub = node.create_publisher(Int32, "steps", 10)
    _matched(pub)
    for i in range(3):
        pub.publish(Int32(data=i))
    with pytest.raises(ValueError, match="bad step 1"):
        loop.spin_until(lambda: False, timeout=20)
    assert handled == [0, 1]                               # the run stopped at the failing message
    # The loop goes on afterwards: a later message is handled.
    pub.publish(Int32(data=7))
    assert loop.spin_until(lambda: 7 in handled, timeout=20)
    loop.close()
    err = capfd.readouterr().err
    assert "bad step 1" not in err and "FATAL" not in err, err


def test_a_raw_subscription_gets_the_serialized_buffer(ros):
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Int32

    from bridge_sim.ros import lockstep
    ctx, make, _ = ros
    node = make("raw")
    got = []
    node.create_subscription(Int32, "raw", got.append, 10, raw=True)
    loop = lockstep.Loop(ctx, [node])
    pub = node.create_publisher(Int32, "raw", 10)
    _matched(pub)
    pub.publish(Int32(data=123456))
    assert loop.spin_until(lambda: got, timeout=20)
    assert isinstance(got[0], bytes) and deserialize_message(got[0], Int32).data == 123456
    loop.close()


def test_a_failing_service_is_logged_left_unanswered_and_the_loop_goes_on(ros, capfd):
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rcl_interfaces.srv import ListParameters

    from bridge_sim.ros import lockstep
    ctx, make, domain = ros
    node = make("server")
    calls = []

    def serve(request, response):
        calls.append(request.prefixes)
        if len(calls) == 1:
            raise ValueError("first request refused")
        response.result.names = ["answered"]
        return response
    node.create_service(ListParameters, "/lockstep_test/list", serve)
    loop = lockstep.Loop(ctx, [node])
    cctx = Context()
    rclpy.init(context=cctx, domain_id=domain)
    client_node = Node("client", context=cctx)
    try:
        cli = client_node.create_client(ListParameters, "/lockstep_test/list")
        assert cli.wait_for_service(timeout_sec=20)
        ex = SingleThreadedExecutor(context=cctx)
        ex.add_node(client_node)
        first = cli.call_async(ListParameters.Request(prefixes=["one"]))
        second = cli.call_async(ListParameters.Request(prefixes=["two"]))
        spinner = threading.Thread(target=ex.spin_until_future_complete, args=(second,), kwargs={"timeout_sec": 30})
        spinner.start()
        assert loop.spin_until(lambda: len(calls) == 2, timeout=30)      # the failure did not stop the loop
        spinner.join(40)
        assert second.done() and list(second.result().result.names) == ["answered"]
        assert not first.done()            # responses come in order: the first was never answered
        assert calls == [["one"], ["two"]]
    finally:
        loop.close()
        client_node.destroy_node()
        cctx.shutdown()
    assert "service /lockstep_test/list: ValueError: first request refused" in capfd.readouterr().err


WAITER = """
import sys
import rclpy
from rclpy.node import Node
from bridge_sim.ros import lockstep
rclpy.init(domain_id=int(sys.argv[1]))
node = Node("waiter")
loop = lockstep.Loop(rclpy.get_default_context(), [node])
print("WAITING", flush=True)
print("RETURNED", loop.spin_once(3600.0), flush=True)
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_wakes_a_waiting_loop(sig):
    """A node process blocked in spin_once (an hour's timeout) ends on SIGTERM / SIGINT instead of
    hanging: SIGTERM returns False (the context is down), SIGINT raises KeyboardInterrupt."""
    with launcher.DomainLease() as lease:
        p = subprocess.Popen([sys.executable, "-c", textwrap.dedent(WAITER), str(lease.domain_id)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(REPO))
        try:
            assert p.stdout.readline().strip() == "WAITING"
            time.sleep(0.5)
            os.kill(p.pid, sig)
            out, err = p.communicate(timeout=60)
        finally:
            if p.poll() is None:
                p.kill()
                p.wait(10)
    if sig == signal.SIGTERM:
        assert out.strip() == "RETURNED False", (out, err)
    else:
        assert "RETURNED" not in out and "KeyboardInterrupt" in err, (out, err)
