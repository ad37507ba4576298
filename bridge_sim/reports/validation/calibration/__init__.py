"""Calibrate the R-447 bridge models (Priest River, Devil's River) to the report's static numbers.

R-447 gives the spans, truss and stringer spacings (§4.1), the panels of Priest River only, and,
for the analysis trains of §5, the maximum static stress of ten designated members and the maximum
static deflection of the designated joints (Tables 3 and 5), and the AREA limits (Table 7). It
gives neither the truss depth, the chord curve, Devil's River's panel layout, the member areas nor
the axle loads of the analysis train. This package derives them from the report's numbers
with the engine's own static pass (bridge_sim.static.static_pass), and prints the comparison.

The derivation, in order:

1. Car weight (Priest River). In a parallel-chord truss the force in diagonal 22 (U1-L2) is the
   panel shear divided by sin(theta): its reversal ratio (-166 / +3970 psi, Table 3) depends on the
   train alone, not on the depth or the areas. With the locomotive fixed at the GN test engine
   (4 x 65.0 kip), the ratio fixes the car weight.
2. Areas. The trusses are statically determinate, so member forces do not depend on the areas:
   each designated member's area is its maximum static force under the analysis train divided by
   the report's maximum static stress. Every other member takes the area of the designated member
   of its kind (one section per kind: bottom chord, top chord, end posts, hangers, diagonals; the
   verticals that are not hangers take the hangers' section).
3. Depth (Priest River): the one depth for which node 4 deflects 0.6443 in. Nodes 2 and 6 are then
   predictions (they come out within 0.1 % of Table 3).
4. Panels (Devil's River): ten equal panels on a span that gives both of Table 7's rounded limits:
   22.8 % for the main members (16 + 600/(S - 30) + 100/22: S from 296.1 to 302.2 ft) and 42.8 % for
   the hangers (40 - 3 L^2/1600 + 100/22: L from 30.07 to 30.94 ft). S = 301.5 ft, L = 30.15 ft.
   (The previous reading, 28 + 8 x 30.5 + 28 ft on 300 ft, is kept as a variant.)
5. Chord curve (Devil's River): hip height h1 at U1/U9, crown height h5 at U5 and the curve
   y = h1 + (h5 - h1) (1 - |u|^q), u = (x - S/2) / (S/2 - x_U1), fitted by least squares on
   the layout of step 4 to the five designated deflections and diagonal 30's reversal (-323 /
   +4811 psi, Table 5).

Variants (documented readings, written beside the primary files by ``--write`` (scripts/calibrate_r447.py)): Priest River as the
18-joint, 33-member Warren with vertical end posts that the far-truss offsets imply
(priest_river_vertical_end_posts.yaml), and Devil's River on 28 + 8 x 30.5 + 28 ft panels
(devils_river_end_panels.yaml).

The parameters below are the rounded results; ``--fit`` reruns steps 1, 3, 4 and 5 and prints what
they give, ``--write`` (scripts/calibrate_r447.py) regenerates config/bridges/priest_river.yaml and devils_river.yaml from the
parameters (the files say "generated"; edit the parameters, not them). Without options the script
rebuilds the models from the parameters, checks that the files on disk agree, and prints the
static comparison with the report from the files through config.load_scenario.

Modules: model (parameters, geometry, specs, static pass), fit (the searches), files (the bridge
files), notes (their headers and notes), compare (the printout). The loaders of the engine's files
(bridge_sim.config) are passed in by the entry point.
"""
from .compare import check_car_axles, compare, print_fit, run  # noqa: F401
from .files import (DEVILS_TEST_MAX, PRIEST_TEST_MAX, bridge_yaml, check_file, fmt_ft, readings,  # noqa: F401
                    train_file, write_bridges)
from .fit import (fit_car, fit_curve, fit_depth, fit_depth_vertical_end_posts, fit_panels, hanger_panel,  # noqa: F401
                  span_range)
from .model import (CAR_AXLE_KIP, DEVILS, DEVILS_CURVE, DEVILS_END_PANELS, DEVILS_PANEL_COUNT,  # noqa: F401
                    DEVILS_PANELS, DEVILS_SPAN_FT, E_STEEL, EQUAL_PANELS, EQUAL_PANELS_CURVE, FT, IN, KIP, LB,
                    PRIEST, PRIEST_DEPTH_FT, PRIEST_VERTICAL_DEPTH_FT, PSI, RAIL_SPACING, RHO_STEEL, TABLE7, derive,
                    devils_geometry, make_spec, priest_geometry, priest_geometry_vertical_end_posts, results,
                    static_envelope, targets, warren, with_car)
