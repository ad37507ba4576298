# Parameters of bridge_sim's vehicle node (one per vehicle; its node name is vehicle_<index>).
# Per run give: -p scenario:=FILE -p vehicle_index:=I [-p speed:='40 mph'] [-p initial_condition:=NAME]
# (the same scenario, speed and initial condition as the bridge). See docs/ros.md.
/**:
  ros__parameters:
    use_sim_time: false          # its stamps are step * dt, from the bridge's step index
    step_timeout: 5.0            # s without kinematics before giving up (the bridge died or hangs)
    match_timeout: 30.0          # s to wait for the first kinematics and for the state listeners
    state_subscribers: 1         # vehicle_state listeners to wait for before step 0 (the recorder)
    wait_for_recorder: true      # and the recorder's contact_forces subscription (with the bridge's)
    recorder_node: recorder
