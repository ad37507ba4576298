"""The headers and notes of the bridge files the calibration writes (config/bridges/*.yaml): what the
report gives, what is chosen, and the calibration's results, as the files document them."""

PRIEST_HEADER = """name: Priest River bridge (GN No. 244), R-447 bridge no. 3
description: >
  Great Northern Railway, Priest River, Idaho (R-447 §4.1.1): a 200 ft Warren through truss of
  eight 25 ft panels, trusses 19 ft 4 in apart, open deck on stringers 7 ft 6 in apart, single
  tangent track. Model of Tables 3 and 4 (and the Priest River half of Table 7)."""

PRIEST_NOTES = """
Given by the report: span, panels, truss and stringer spacings, deck. Everything else is chosen
here and derived by scripts/calibrate_r447.py (run it to see the numbers):
* Truss: Warren with verticals at every panel point and inclined end posts, parallel chords.
  Diagonals U1-L2, L2-U3, ... meet at L2, L4, L6, so the verticals at L1, L3, L5, L7 are
  hangers and those at L2, L4, L6 carry nothing under deck loads (posts).
* Numbering. The tables name members 3 (bottom chord), 11 (top chord), 15 (hanger), 22 (diagonal,
  +3970/-166 psi) and 29 (end post), and nodes 2, 4, 6, with node 4 deflecting most. Nodes 2 and
  6 deflect 69 % and 72 % of node 4: quarter points, whereas a bottom chord numbered 1..9 from
  the left would put node 4 at 75 ft, node 2 at 25 ft and node 6 at 125 ft. So the deck joints L1..L7
  are joints 1..7 (node k is Lk), the top joints U1..U7 are 8..14 and the supports L0, L8 are
  15, 16 (free joints first, supports last, as stiffness programs of the time numbered them).
  Members: bottom chord L0-L1..L7-L8 = 1..8, top chord U1-U2..U6-U7 = 9..14, verticals
  U1-L1..U7-L7 = 15..21, diagonals U1-L2..L6-U7 = 22..27, end posts L0-U1 = 28, U7-L8 = 29.
  That order gives every designated member its table kind: 3 = L2-L3, 11 = U3-U4, 15 = U1-L1,
  22 = U1-L2 (its small reversal, -166 against +3970 psi, is the panel-2 shear while only the
  leading truck of the first locomotive is on the span), 29 = U7-L8.
  The report's far-plane counterparts are +18 (joints) and +33 (members): its near truss had
  18 joints and 33 members (2j - 3 = m, determinate), two joints and four members more than this
  16-joint, 29-member truss, which we could not identify from the text. The offsets are kept so
  that far-plane ids are the tables' (36, 44, 48, 55, 62; nodes 20, 22, 24); joint ids 17-18 and
  member ids 30-33 are unused.
* Areas: one section per kind, that of the designated member of the kind, which is its maximum
  static force under the analysis train (config/trains/priest_river_analysis.yaml) divided by
  the maximum static stress of Table 3; posts take the hangers' section. (The truss is
  determinate, so the forces do not depend on the areas.)
* Depth 32 ft 0 in (L/6.25): the depth for which node 4 deflects 0.6443 in (32.00 ft).
  With one section per kind, nodes 2 and 6 then come out at 0.4449 and 0.4636 in (Table 3:
  0.4447, 0.4638); fully stressed members (area = own force / stress of the kind) would need a
  47 ft depth for node 4 and put nodes 2 and 6 4-8 % low.
* E = 29,000 ksi; steel 490 lb/ft^3, half of each member to each end joint (§2.1). Floor system
  1.0 kip/ft (track with guard rails and ties 0.33, two stringers 0.35, floor beams 0.22,
  lateral and sway bracing, portals and gussets 0.10), spread equally over the deck joints (§2.1).
* AREA limits (Table 7): span 200 ft for the chords, diagonals and end posts: 16 + 600/170 +
  100/19.33 = 24.7 %; hangers on the 25 ft panel: 40 - 3 x 25^2/1600 + 100/19.33 = 44.0 %.
"""

DEVILS_HEADER = """name: Devil's River bridge (SP No. 393.14), 300 ft span (301.5 ft model), R-447 bridge no. 4
description: >
  Southern Pacific, Devil's River, Texas (R-447 §4.1.2): one of the 300 ft curved-chord Warren
  through-truss spans, trusses 22 ft apart, ballasted steel-plate deck on stringers 7 ft apart,
  single tangent track. Model of Tables 5 and 6 (and the Devil's River half of Table 7)."""

DEVILS_NOTES = """
Given by the report: span, truss and stringer spacings, deck. Everything else is chosen here and
derived by scripts/calibrate_r447.py (run it to see the numbers):
* Panels: ten, symmetric about node 5 (midspan). The designated nodes 2, 3, 5, 7, 8 deflect 56,
  80, 100, 81, 59 % of the largest (node 5): they sit near 0.2, 0.3, 0.5, 0.7, 0.8 of the span,
  i.e. node k is Lk of a 10-panel bottom chord. The far-plane offset 20 = 11 bottom + 9 top
  joints, and 37 = 2 x 20 - 3 members: a determinate 10-panel Warren with verticals.
  The report gives "two, 300 ft. spans" with "comparable panel lengths", but no panel lengths;
  Table 7's limits are rounded figures: 22.8 % (main members, 16 + 600/(S - 30) + 100/22) for any
  span S from 296.1 to 302.2 ft, 42.8 % (hangers, 40 - 3 L^2/1600 + 100/22) for any panel L from
  30.07 to 30.94 ft, i.e. ten equal panels on a span from 300.7 to 309.4 ft. Ten equal panels on
  301.5 ft (30.15 ft each) give both: 22.755 and 42.841 %. L0..L10 at 0, 30.15, ..., 301.5 ft.
  (Ten 30 ft panels would give 42.86 %, printed 42.9.) The other reading, 28 + 8 x 30.5 + 28 ft on
  300 ft, is kept as config/bridges/devils_river_end_panels.yaml: it fits the deflections a little
  worse (1.86 % against 1.58 %) and the impact tables no better (docs/validation.md, section 10).
* Truss: Warren with verticals and inclined end posts; diagonals U1-L2, L2-U3, ... meet at L2,
  L4, L6, L8; the verticals at L1, L3, L5, L7, L9 are hangers, those at L2, L4, L6, L8 take the
  kinks of the curved top chord.
* Numbering: deck joints L1..L9 = 1..9, top joints U1..U9 = 10..18, supports L0 = 19, L10 = 20
  (as for Priest River). Members: bottom chord 1..10, then the top polygon L0-U1-..-U9-L10 as
  11..20 (end post 11, top chord 12..19, end post 20), verticals U1-L1..U9-L9 = 21..29,
  diagonals U1-L2..L8-U9 = 30..37. So 5 = L4-L5 (bottom chord), 11 = L0-U1 (end post), 14 =
  U3-U4 (top chord), 21 = U1-L1 (hanger), 30 = U1-L2 (diagonal, +4811/-323). Member 11 is the
  end post and 14 the top chord because §5.1.1 B2 and Table 7 quote member 11's impacts (4.9 %
  at 30 mph, 17.43 % at 40, 17.67 % at 60) for the end posts and member 14's (3.62 %, 16.3 %,
  16.9 % at 70) for the top chord; B1 repeats member 11's numbers under both headings.
* Areas: one section per kind, that of the designated member of the kind (maximum static force
  under config/trains/devils_river_analysis.yaml divided by Table 5's stress); verticals that are
  not hangers take the hangers' section.
* Top chord: y = h1 + (h5 - h1)(1 - |u|^q), u = (x - S/2)/(S/2 - 30.15 ft), through U1..U9,
  with h1 = 39.57 ft (U1, U9), h5 = 52.51 ft (U5, L/5.7), q = 2.31: the least-squares fit of the
  five designated deflections and of diagonal 30's reversal (-323 psi); deflections within 1.58 %
  (node 3). (On ten 30 ft panels the same fit gave h1 = 39.07 ft, h5 = 51.70 ft, q = 2.34.)
* Ballasted deck (§5.2): no damping, and the ballast lumped at the deck joints with the floor:
  4.5 kip/ft in all (ballast and ties 2.8, track 0.15, steel plate, transverse beams at 2 ft 6
  in and stringers 1.05, floor beams 0.25, bracing and gussets 0.25).
* AREA limits (Table 7). As §5.2 says, the report compares with the full (not 90 %
  ballasted-deck) values, so pass ballasted=False to bridge_sim.arema.member_limits: main members
  16 + 600/271.5 + 100/22 = 22.76 % (22.8); hangers, on the 30.15 ft panels, 40 - 3 x 30.15^2/1600
  + 100/22 = 42.84 % (42.8).
"""


PRIEST_VERTICAL_HEADER = """name: Priest River bridge (GN No. 244), 18-joint reading (variant)
description: >
  The Priest River bridge as priest_river.yaml, but read as the 18-joint, 33-member near truss that
  R-447's far-truss offsets (+18 joints, +33 members) imply: a Warren with vertical end posts. A
  documented variant, not the primary model (its notes say why)."""

PRIEST_VERTICAL_NOTES = """
Everything as in config/bridges/priest_river.yaml (span, panels, spacings, floor, E, density,
train, one section per kind from Table 3's stresses) except the truss, derived by
scripts/calibrate_r447.py (priest_geometry_vertical_end_posts):
* 18 joints, 33 members (2j - 3 = m): top chord U0-U8 over the supports, vertical end posts
  U0-L0 and U8-L8, diagonals U0-L1, L1-U2, U2-L3, L3-U4 and mirrored. (Starting them the other way,
  L0-U1, ..., leaves the end posts without force, against Table 3's -3687 psi in member 29.)
  Hangers U2-L2, U4-L4, U6-L6. The end-panel diagonals U0-L1, L7-U8 carry the end shear and take
  the end posts' section.
* It fits Table 3 worse than the primary reading, whatever the depth: member 22's reversal, which
  depends on the train alone, is -534 psi (Table 3: -166; the tension diagonal of panel 6, L5-U6,
  the closest of them), and node 4 cannot come down to 0.6443 in with one section per kind: the
  closest, at a depth of 48.8 ft (L/4.1), is 0.823 in (+28 %).
* Numbering: L1..L7 = 1..7, U0..U8 = 8..16, L0 = 17, L8 = 18; members: bottom chord 1-8, top chord
  U1-U2..U6-U7 = 9-14, hangers 15-17, posts 18-21, diagonals 22-27 (22 = L5-U6), end posts 28, 29,
  top chord U0-U1, U7-U8 = 30, 31, end-panel diagonals 32, 33. The far truss is +18 / +33 exactly.
"""

DEVILS_END_HEADER = """name: Devil's River bridge (SP No. 393.14), 28 + 8 x 30.5 + 28 ft panels (variant)
description: >
  The Devil's River span as devils_river.yaml, but 300 ft long with 30 ft 6 in interior and 28 ft end
  panels: the other reading of Table 7's 42.8 % (the primary model until issue 9)."""

DEVILS_END_NOTES = """
Everything as in config/bridges/devils_river.yaml (truss, numbering, one section per kind from
Table 5's stresses, floor and ballast, E, density, train) except the panels and the chord curve,
derived by scripts/calibrate_r447.py:
* Panels: 40 - 3 L^2/1600 + 100/22 = 42.8 % (Table 7, hangers) for L = 30.51 ft: eight interior
  panels of 30 ft 6 in (42.80 % for every hanger) on a 300 ft span leave 28 ft for each end panel:
  L0..L10 at 0, 28, 58.5, 89, 119.5, 150, 180.5, 211, 241.5, 272, 300 ft.
* Top chord: y = h1 + (h5 - h1)(1 - |u|^q), u = (x - 150 ft)/(150 ft - 28 ft), h1 = 36.57 ft,
  h5 = 51.64 ft, q = 2.05: the least-squares fit of the five designated deflections and diagonal
  30's reversal. Deflections within 1.86 % (node 3), against 1.58 % on ten equal 30.15 ft panels.
"""
