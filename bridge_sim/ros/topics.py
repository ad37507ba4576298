"""Topic names and QoS of a bridge_sim system. Names are relative, so a namespace or remapping
places a whole system under e.g. /line_4/bridge_17; /clock is global by ROS convention (see
docs/ros.md for keeping several systems' clocks apart)."""

WHEEL_KINEMATICS = "wheel_kinematics"      # bridge_sim_msgs/WheelKinematics, bridge -> vehicles (broadcast)
CONTACT_FORCES = "contact_forces"          # bridge_sim_msgs/WheelContactForces, each vehicle -> bridge
BRIDGE_RESPONSE = "bridge_response"        # bridge_sim_msgs/BridgeResponse
VEHICLE_STATE = "vehicle_state"            # bridge_sim_msgs/VehicleState
COUPLER_STATES = "coupler_states"          # bridge_sim_msgs/CouplerState, each coupled vehicle -> the others
BRIDGE_MODEL = "bridge_model"              # bridge_sim_msgs/BridgeModel, latched (transient local)
IMPACT_ENVELOPE = "impact_envelope"        # bridge_sim_msgs/ImpactEnvelope
DIAGNOSTICS = "diagnostics"                # diagnostic_msgs/DiagnosticArray (or /diagnostics: absolute_diagnostics)
ABSOLUTE_DIAGNOSTICS = "/diagnostics"      # where diagnostic_aggregator and dashboards look
MEASURED = "measured"                      # bridge_sim_msgs/MeasuredValue, sensors -> monitor
MEASURED_ENVELOPE = "measured_envelope"    # bridge_sim_msgs/MeasuredEnvelope, monitor -> anyone
MARKERS = "markers"                        # visualization_msgs/MarkerArray, scene -> 3-D tools
TF_STATIC = "/tf_static"                   # tf2_msgs/TFMessage, bridge: world -> bridge frame
CLOCK = "/clock"                           # rosgraph_msgs/Clock


def vehicle_pose(index):
    """geometry_msgs/PoseStamped of vehicle ``index`` (scene node), next to its node's name."""
    return f"vehicle_{int(index)}/pose"


def diagnostics_topic(absolute):
    """The diagnostics topic of a node: relative (in the system's namespace) or /diagnostics."""
    return ABSOLUTE_DIAGNOSTICS if absolute else DIAGNOSTICS


def lockstep_qos():
    """Reliable, keep-all: no lockstep message may be dropped."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE, depth=1000)


def latched_qos():
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def diagnostics_qos():
    """Reliable, keep the last 100: rejections are rare but each one should be seen."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE)


def clock_qos():
    """Reliable, keep-all (as the lockstep topics): matches both reliable and best-effort /clock
    subscribers, and a reliable one that lags (the recorder) still gets every tick; a keep-last
    writer would overwrite ticks it has not delivered yet once the lockstep runs ahead of it."""
    return lockstep_qos()
