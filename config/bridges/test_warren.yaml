name: Test Warren truss (4 panels)
kind: truss
plane_spacing: "20 ft"
floor: {stringer_spacing: "7 ft 6 in", mass: "40000 kg"}
material: {E: "29000 ksi", density: "490 lb/ft^3"}
joints:
  - {id: 1, x: "0 ft", y: "0 ft"}
  - {id: 2, x: "25 ft", y: "0 ft"}
  - {id: 3, x: "50 ft", y: "0 ft"}
  - {id: 4, x: "75 ft", y: "0 ft"}
  - {id: 5, x: "100 ft", y: "0 ft"}
  - {id: 6, x: "12.5 ft", y: "20 ft"}
  - {id: 7, x: "37.5 ft", y: "20 ft"}
  - {id: 8, x: "62.5 ft", y: "20 ft"}
  - {id: 9, x: "87.5 ft", y: "20 ft"}
members:
  - {id: 1, start: 1, end: 2, area: "20 in^2", kind: bottom_chord}
  - {id: 2, start: 2, end: 3, area: "20 in^2", kind: bottom_chord}
  - {id: 3, start: 3, end: 4, area: "20 in^2", kind: bottom_chord}
  - {id: 4, start: 4, end: 5, area: "20 in^2", kind: bottom_chord}
  - {id: 5, start: 6, end: 7, area: "25 in^2", kind: top_chord}
  - {id: 6, start: 7, end: 8, area: "25 in^2", kind: top_chord}
  - {id: 7, start: 8, end: 9, area: "25 in^2", kind: top_chord}
  - {id: 8, start: 1, end: 6, area: "15 in^2", kind: end_post}
  - {id: 9, start: 6, end: 2, area: "12 in^2", kind: diagonal}
  - {id: 10, start: 2, end: 7, area: "12 in^2", kind: diagonal}
  - {id: 11, start: 7, end: 3, area: "12 in^2", kind: diagonal}
  - {id: 12, start: 3, end: 8, area: "12 in^2", kind: diagonal}
  - {id: 13, start: 8, end: 4, area: "12 in^2", kind: diagonal}
  - {id: 14, start: 4, end: 9, area: "12 in^2", kind: diagonal}
  - {id: 15, start: 9, end: 5, area: "15 in^2", kind: end_post}
supports:
  - {joint: 1, type: pin}
  - {joint: 5, type: roller}
deck_joints: [1, 2, 3, 4, 5]
numbering: {far_joint_offset: 9, far_member_offset: 15}
report: {members: [2, 5, 11], joints: [3]}
