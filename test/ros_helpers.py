"""Helpers shared by the ROS tests that feed nodes hand-built messages (test_monitor, test_replay)."""
import numpy as np
import pytest


def context_fixture(domain_id):
    """A module-scoped `ctx` fixture: an rclpy context of the test process on `domain_id`."""
    @pytest.fixture(scope="module")
    def ctx():
        import rclpy
        from rclpy.context import Context
        c = Context()
        rclpy.init(context=c, domain_id=domain_id)
        yield c
        rclpy.shutdown(context=c)
    return ctx


def params(**kw):
    from rclpy.parameter import Parameter
    return [Parameter(k, value=v) for k, v in kw.items()]


def partitioned_dofs(case, scenario, ic):
    """The DOF vector of every step of the in-process partitioned run (the loop simulate runs)."""
    from bridge_sim import coupling

    class Capture(coupling.Recorder):
        def record(self, n, t, D, active, body=None, contact=None, rows=None):
            super().record(n, t, D, active, body, contact, rows=rows)
            self.out.append(D[0].copy())

    rec = Capture(case.model, 1, int(case.n_steps[0]), [], [], False)
    rec.out = []
    coupling.run_partitioned(case, scenario, ic, rec)
    return rec.out


def response_msgs(model, dt, Ds):
    """BridgeResponse of each step's DOF vector, built here from the model's output rows."""
    from bridge_sim_msgs.msg import BridgeResponse
    out = []
    for n, D in enumerate(Ds):
        force = model.R @ D
        m = BridgeResponse(step=n, joint_deflection=(-model.Jv @ D).tolist(), joint_displacement_x=(model.Ju @ D).tolist(),
                           member_force=force.tolist(), member_stress=(force / model.stress_divisor).tolist())
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(int(round(n * dt * 1e9)), 1_000_000_000)
        out.append(m)
    return out


def model_msg_of(case):
    from bridge_sim_msgs.msg import BridgeModel
    m = case.model
    return BridgeModel(name=m.spec.name, joint_ids=list(m.joint_ids), member_ids=list(m.member_ids),
                       member_kinds=list(m.member_kinds), member_planes=list(m.member_planes),
                       joint_planes=list(m.joint_planes), member_area=np.asarray(m.member_area, float).tolist(),
                       dt=float(case.dt), n_steps=int(case.n_steps[0]))


def run_killing(system, node, at_step, timeout):
    """Run a RosSystem and SIGKILL `node` from the collector's callback as the response of `at_step`
    arrives (at any run speed the kill lands long before the run's end; a supervisor poll could
    come too late). The run must fail: returns (the RosRunError, exit codes, the step of the kill)."""
    import signal
    from bridge_sim.ros import launcher
    killed = {}

    def kill(step):
        if not killed and step >= at_step:
            killed["step"] = step
            system.kill(node, signal.SIGKILL)
    try:
        system._init_local()
        system.collector.on_step = kill
        with pytest.raises(launcher.RosRunError) as err:
            system.run(timeout)
        codes = {n: p.poll() for n, p in system.procs.items()}
    finally:
        system.close()
    return err.value, codes, killed["step"]
