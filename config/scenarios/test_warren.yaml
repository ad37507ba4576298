name: Test Warren, two cars
bridge: test_warren
tracks: [{name: main, offset: "0 ft"}]
trains: [{train: test_two_cars, track: main}]
speeds: ["40 mph", "60 mph"]
initial_conditions:
  - {name: none}
  - {name: bounce_roll, bounce: "0.5 in", roll: "0.04 rad"}
outputs: {members: report, joints: report, units: {stress: psi, deflection: in, force: kip, speed: mph}}
