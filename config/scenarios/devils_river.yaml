name: R-447 Devil's River, Tables 5 and 6
description: >
  The R-447 demonstration on a 300 ft span of the Devil's River bridge (SP No. 393.14): two
  locomotives and four cars, four-axle rigid bodies (7,000 / 11,200 lbf/in per wheel) at
  30-70 mph, without initial conditions (Table 5) and with 0.5 in bounce and 0.04 rad roll of
  every vehicle on entry (Table 6).
notes: |
  Track on the bridge centreline, wheel contact points 59 in apart (see priest_river.yaml).
  As in §5.2: the ballast mass is lumped at the deck joints (in the bridge's floor mass) and
  there is no damping. Train's first axle on L0 at t = 0, running towards +x. Partitioned
  coupling and Newmark average acceleration (the engine's defaults).
  Time step 1 ms instead of the default (20 steps per period of mode 12, here 4.16 ms, too
  coarse for the hangers and diagonals): at 50 mph with bounce and roll the hanger's impact moves
  16.44 -> 12.78 -> 12.05 -> 11.86 % for dt = 4.16, 2.08, 1.04, 0.52 ms; at 1 ms against 0.5 ms
  the designated impacts at 30 and 70 mph differ by 0.31 points at most. (The compression side of
  diagonal 30, static -323 psi against +4811, converges more slowly: 12.1 % at 1.04 ms, 10.3 %
  at 0.52 ms, no initial conditions, 50 mph.)
bridge: devils_river
tracks: [{name: main, offset: "0 ft", rail_spacing: "59 in"}]
trains: [{train: devils_river_analysis, track: main}]
speeds: ["30 mph", "40 mph", "50 mph", "60 mph", "70 mph"]
initial_conditions:
  - {name: none}
  - {name: bounce_roll, bounce: "0.5 in", roll: "0.04 rad"}
damping: {model: none}
solver: {dt: "1 ms"}
outputs: {members: report, joints: report, units: {stress: psi, deflection: in, force: kip, speed: mph}}
