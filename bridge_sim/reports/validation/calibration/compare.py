"""The calibration's printout: the static comparison with the report, the searches (--fit), the
check of the bridge files on disk; the loaders are the entry point's (bridge_sim.config)."""
import numpy as np

from ....arema import member_limits
from ....bridge import BridgeModel
from ....coupling import travel_distance
from ....static import static_pass
from ....vehicles import G_ACC, build_fleet
from .. import paths
from .files import check_file, readings, train_file, write_bridges
from .fit import fit_car, fit_curve, fit_depth, fit_depth_vertical_end_posts, fit_panels
from .model import (CAR_AXLE_KIP, DEVILS, DEVILS_CURVE, DEVILS_END_PANELS, DEVILS_PANELS, EQUAL_PANELS,
                    EQUAL_PANELS_CURVE, KIP, PRIEST, PRIEST_DEPTH_FT, PRIEST_VERTICAL_DEPTH_FT, TABLE7, derive,
                    devils_geometry, priest_geometry, results, targets, with_car)


def _limits_line(info, model):
    lim = member_limits(model, ballasted=False)
    hang = np.array(model.member_kinds) == "hanger"
    parts = []
    for kind in TABLE7[info["name"]]:
        if kind != "hanger":
            parts.append(f"{kind.replace('_', ' ')} {TABLE7[info['name']][kind]} | "
                         f"{100 * lim[model.member_kinds.index(kind)]:.2f}")
            continue
        mid = next(m for m, kd in info["kinds"].items() if kd == "hanger")
        parts.append(f"hanger {TABLE7[info['name']][kind]} | {100 * lim[model.member_ids.index(mid)]:.2f}"
                     f" (all {np.sum(hang)}: {100 * lim[hang].min():.3f}-{100 * lim[hang].max():.3f})")
    return "  AREA limit, % (Table 7 | model):  " + ", ".join(parts)


def compare(info, load_scenario):
    """Static pass of the scenario file's train over the bridge file, against the report."""
    sc = load_scenario(paths.scenario(info["scenario"]))
    model = BridgeModel(sc.bridge)
    fleet, layout = build_fleet(sc)
    st = static_pass(model, fleet, layout, travel_distance(layout, model.deck_x))
    ours, theirs = results(model, st, info), targets(info)
    print(f"\n{info['name']}: static maxima under {sc.traffic[0].train.name!r}")
    print(f"  {'':14s}{'R-447':>10s}{'model':>10s}{'diff %':>9s}")
    worst = 0.0
    for k, ref in theirs.items():
        mid = k[1:].rstrip('-')
        label = (f"member {mid} ({info['kinds'][mid].replace('_', ' ')}{', min' if k.endswith('-') else ''})"
                 if k[0] == "m" else f"node {k[1:]}")
        d = 100 * (ours[k] - ref) / abs(ref)
        worst = max(worst, abs(d))
        unit = "psi" if k[0] == "m" else "in"
        print(f"  {label:32s}{ref:>10.4g}{ours[k]:>10.4g} {unit:3s}{d:>+7.2f}")
    print(_limits_line(info, model))
    mass = model.joint_mass.sum()
    steel = sum(m.density * m.A * np.hypot(*np.subtract(*[(j.x, j.y) for j in sc.bridge.joints if j.id in (m.start, m.end)]))
                for m in sc.bridge.members) * 2
    f1 = model.modes(1).frequencies[0]
    print(f"  mass {mass / 1000:.0f} t (truss steel, both trusses, {steel / 1000:.0f} t); first frequency {f1:.2f} Hz")
    return worst


def check_car_axles(trains):
    """The trains' car axle loads against the calibration's: 0, else 1 with a line each."""
    rc = 0
    for t in trains:
        cars = [v for v in t.vehicles if v.name.startswith("car")]
        axle = {round((v.body_mass / 4 + 2 * v.unsprung_mass) * G_ACC / KIP, 3) for v in cars}
        if axle != {CAR_AXLE_KIP}:
            print(f"{t.file}: car axle load {axle} kip, the calibration uses {CAR_AXLE_KIP}")
            rc = 1
    return rc


def print_fit(train_p, train_d):
    """Rerun the searches that chose the parameters and print what they give."""
    car = fit_car(train_p)
    f = derive(priest_geometry(PRIEST_DEPTH_FT), with_car(train_p, 65.5), PRIEST)[3]
    print(f"step 1: car axle load reproducing member 22's -166/+3970 psi: {car:.3f} kip "
          f"(used: {CAR_AXLE_KIP}); with 65.5 kip cars (262 kip) it would be "
          f"{PRIEST['stress']['22'] * f[1][21] / f[0][21]:.1f} psi")
    print(f"step 3: Priest River depth for node 4 = 0.6443 in: {fit_depth(train_p):.3f} ft (used: {PRIEST_DEPTH_FT})")
    panels, (lo, hi) = fit_panels()
    print(f"step 4: Devil's River spans giving Table 7's 22.8 and 42.8 % on ten equal panels: {lo:.1f}-{hi:.1f} ft; "
          f"panels {panels[0]:g} ft (used: {DEVILS_PANELS[0]:g})")
    h1, h5, q = fit_curve(train_d, DEVILS_PANELS)
    print(f"step 5: Devil's River chord: h1 = {h1:.3f} ft, h5 = {h5:.3f} ft, q = {q:.3f} (used: {DEVILS_CURVE})")
    h1, h5, q = fit_curve(train_d, DEVILS_END_PANELS["panels"])
    print(f"variant: 28 + 8 x 30.5 + 28 ft panels: h1 = {h1:.3f} ft, h5 = {h5:.3f} ft, q = {q:.3f} "
          f"(used: {DEVILS_END_PANELS['curve']})")
    depth = fit_depth_vertical_end_posts(train_p)
    print(f"variant: Priest River with vertical end posts, depth closest to node 4 = 0.6443 in: {depth:.2f} ft "
          f"(used: {PRIEST_VERTICAL_DEPTH_FT})")
    _print_layouts(train_d)


def _print_layouts(train_d):
    for label, geom in ((f"ten equal {DEVILS_PANELS[0]:g} ft panels", devils_geometry(**DEVILS_CURVE, panels=DEVILS_PANELS)),
                        ("ten equal 30 ft panels", devils_geometry(**EQUAL_PANELS_CURVE, panels=EQUAL_PANELS)),
                        ("28 + 8 x 30.5 + 28 ft panels",
                         devils_geometry(**DEVILS_END_PANELS["curve"], panels=DEVILS_END_PANELS["panels"]))):
        _, model, st, _ = derive(geom, train_d, DEVILS)
        r, t = results(model, st, DEVILS), targets(DEVILS)
        worst = {c: max(abs(r[k] - t[k]) / abs(t[k]) * 100 for k in t if k[0] == c) for c in "mn"}
        hangers = 100 * member_limits(model, ballasted=False)[np.array(model.member_kinds) == "hanger"]
        print(f"        {label}: stresses within {worst['m']:.2f} %, deflections within {worst['n']:.2f} %, "
              f"hanger limits {hangers.min():.3f}-{hangers.max():.3f} %")


def run(fit, write, load_scenario, load_bridge, load_train):
    """What scripts/calibrate_r447.py does: the exit status (1 if a file or train differs)."""
    train_p = load_train(paths.CONFIG / "trains" / "priest_river_analysis.yaml")
    train_d = load_train(paths.CONFIG / "trains" / "devils_river_analysis.yaml")
    rc = check_car_axles((train_p, train_d))
    if fit:
        print_fit(train_p, train_d)
    if write:
        write_bridges(load_train)
        print("wrote " + ", ".join(f"config/bridges/{n}.yaml" for n in readings()))
    for name, (info, geom, *_) in readings().items():
        problems = check_file(info, geom, load_train(train_file(info)), load_bridge)
        if problems:
            print(f"config/bridges/{name}.yaml differs from the calibration: {'; '.join(problems[:5])} "
                  "(run with --write)")
            rc = 1
    worst = max(compare(PRIEST, load_scenario), compare(DEVILS, load_scenario))
    for name, (info, *_) in readings().items():
        if name not in ("priest_river", "devils_river"):
            print(f"\n(variant {name})", end="")
            compare(info, load_scenario)
    print(f"\nlargest difference from the report: {worst:.2f} %")
    return rc
