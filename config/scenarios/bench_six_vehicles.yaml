name: Test Warren, six cars (lockstep benchmark)
description: >
  bench/lockstep.py: the test_warren truss crossed by six rigid-body cars, one vehicle node each.
  A fixed dt of 2 ms keeps the run at about 3,600 lockstep steps.
bridge: test_warren
tracks: [{name: main, offset: "0 ft"}]
trains: [{train: bench_six_cars, track: main}]
speeds: ["40 mph"]
initial_conditions:
  - {name: bounce_roll, bounce: "0.5 in", roll: "0.04 rad"}
solver: {dt: "2 ms"}
outputs: {members: report, joints: report}
