# Parameters of bridge_sim's monitor node (running impact envelopes). Per run give:
# -p scenario:=FILE [-p speed:='40 mph'] [-p initial_condition:=NAME] [-p output_dir:=DIR].
# See docs/ros.md.
/**:
  ros__parameters:
    use_sim_time: false
    publish_every: 1             # ImpactEnvelope every this many steps (always at the last)
    rate: 0.0                    # > 0: publish at this rate in Hz of simulated time instead
    warn_fraction: 0.9           # WARN when a member's impact passes this fraction of its AREMA limit
    n_steps: 0                   # final step; 0: BridgeModel.n_steps
    exit_at_end: true
    arema_steam: false
    residual_threshold: 0.2      # alarm when a sensor's |measured - twin| passes this fraction of its max |static|
    measured_linger: 2.0         # after the final step, take late readings until none came for this many s
    measured_timeout: 10.0       # ... and wait up to this many s for readings still due by the twin's end
    absolute_diagnostics: false  # true: publish on /diagnostics (where diagnostic_aggregator looks), not <ns>/diagnostics
