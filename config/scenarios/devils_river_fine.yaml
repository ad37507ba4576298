name: R-447 Devil's River, every 1 mph from 20 to 80 mph
description: >
  Devil's River as in devils_river.yaml (Tables 5 and 6), at every 1 mph from 20 to 80 mph, for the
  impact-against-speed curves of Appendix D (Figures 6-17) without R-447's 10 mph gaps (§5.1:
  maxima may fall between the discrete speeds). Envelopes and impacts only (no time histories:
  61 speeds at 1 ms would keep several hundred MB of them).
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
speeds: {from: "20 mph", to: "80 mph", step: "1 mph", unit: mph}
initial_conditions:
  - {name: none}
  - {name: bounce_roll, bounce: "0.5 in", roll: "0.04 rad"}
damping: {model: none}
solver: {dt: "1 ms"}
outputs: {members: report, joints: report, history: false, units: {stress: psi, deflection: in, force: kip, speed: mph}}
