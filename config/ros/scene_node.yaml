# Parameters of bridge_sim's scene node (visualization_msgs/MarkerArray on `markers`, a
# geometry_msgs/PoseStamped per vehicle on `vehicle_<i>/pose`). It needs no scenario: the
# geometry comes from the latched bridge_model. See docs/ros.md ("Pictures").
/**:
  ros__parameters:
    use_sim_time: false
    rate: 10.0                   # frames per second of simulated time (and always the final step)
    colour_by: stress            # stress (coolwarm, compression blue) or impact (impact / AREMA limit)
    deflection_scale: 100.0      # joints drawn displaced by this many times their displacement
    line_width: 0.15             # m
    stress_scale: 0.0            # Pa at full colour; 0: the largest |stress| seen so far
    depth: 1000                  # input subscriptions: reliable, keep last this many
    exit_at_end: true
    frame_wait_steps: 5000       # a frame waits for its vehicles' states of its step until the responses are this far past it
    max_pending: 250             # frames that may wait at once (and frame steps whose states are held ahead)
    end_wait: 5.0                # s (wall clock) the last frames wait after the final step; then dropped (counted)
