# Parameters of bridge_sim's recorder node (MCAP, rosbag2 layout). Per run give
# -p output:=DIR (a bag directory) or FILE.mcap. See docs/ros.md.
/**:
  ros__parameters:
    use_sim_time: true           # log time of unstamped messages (diagnostics) = /clock
    all_topics: false            # true: also every other topic of the graph
    n_steps: 0                   # step that ends the run; 0: BridgeModel.n_steps
    end_linger: 0.5              # s of quiet after the final step before closing, once the peers are gone
    end_timeout: 10.0            # s of quiet after the final step before closing anyway
    flush_every: 1               # steps per MCAP chunk (a crash loses at most this many)
    flush_period: 0.5
    chunk_size: 1048576
    fsync: false
    overwrite: false
    stamp_tolerance: 60.0        # s: header stamps further from the simulated time are not log times
