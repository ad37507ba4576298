# Parameters of bridge_sim's bridge node (ROS 2 params file; `/**` applies to the node whatever
# its name or namespace). Per run give at least: -p scenario:=FILE [-p speed:='40 mph']
# [-p initial_condition:=NAME]. Timeouts are wall-clock seconds. See docs/ros.md.
/**:
  ros__parameters:
    use_sim_time: false          # the bridge makes the simulated time; its stamps are step * dt
    wait_for_monitor: true       # start only once the node `monitor_node` subscribes to bridge_response
    wait_for_recorder: true      # ... and the node `recorder_node`
    monitor_node: monitor
    recorder_node: recorder
    match_timeout: 30.0          # s to wait for the vehicles, monitor and recorder to match
    step_timeout: 5.0            # s to wait for every vehicle's forces of one step
    clock_topic: /clock          # remap it (-r /clock:=/NS/clock) to keep several systems apart
    publish_clock: true
    diagnostics_period: 1000     # steps between diagnostics (and one on every rejected message)
    state_subscribers: 1         # vehicle_state listeners to wait for (only with vehicles inside the bridge)
    # expected_vehicles: [all]   # ids or indices run as vehicle nodes; the rest run inside the bridge
