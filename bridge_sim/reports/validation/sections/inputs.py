"""Section 2: the inputs, given by R-447 and chosen here."""
import numpy as np
import scipy.linalg as sla
import yaml

from ....vehicles import build_fleet
from .. import paths
from ..r447 import BRIDGE_NAMES, BRIDGES
from ..runs import SCENARIOS, r447_ic

IN, KIP = 0.0254, 4448.2216       # m, N
MODES = 8                         # bridge modes computed (each appears once per truss)
SHOWN = 4                         # distinct bridge frequencies shown


def _notes(obj):
    return getattr(obj, "notes", None) or (yaml.safe_load(open(obj.file).read()) or {}).get("notes", "") or ""


def _frequencies(o):
    """(the first distinct bridge frequencies, {vehicle type: body frequencies on rigid ground}), Hz."""
    uniq = []
    for x in o.model.modes(MODES).frequencies:
        if not uniq or abs(x - uniq[-1]) > 1e-6 * x:
            uniq.append(x)
    fl, _ = build_fleet(o.sc)
    veh = {}
    for v in range(len(fl.ids)):
        a = fl.active[v]
        w = sla.eigh(fl.K[v][np.ix_(a, a)], fl.M[v][np.ix_(a, a)], eigvals_only=True)
        veh.setdefault(fl.ids[v].rsplit("_", 1)[0], np.sqrt(np.abs(w)) / (2 * np.pi))
    return uniq[:SHOWN], veh


def _ic_size(o):
    """What the initial conditions do to a locomotive wheel (the first vehicle's first wheel)."""
    fl, _ = build_fleet(o.sc)
    ic = next(c for c in o.sc.initial_conditions if c.name == "bounce_roll")
    b_half = float(np.max(np.abs(fl.G[:, 2])))
    k = float(fl.k[0])
    roll, bounce = abs(ic.roll), abs(ic.bounce)
    return {"roll": roll, "lever": roll * b_half / IN, "b": b_half / IN, "roll_kip": roll * b_half * k / KIP,
            "static_kip": float(fl.static_force[0]) / KIP, "bounce_kip": bounce * k / KIP}


def data(ctx):
    notes = []
    for b in BRIDGES:
        sc = ctx.ours[b].sc
        for label, obj in [("bridge", sc.bridge)] + [("train", tr.train) for tr in sc.traffic]:
            notes.append({"bridge": BRIDGE_NAMES[b], "what": label, "file": str(paths.rel(obj.file)),
                          "notes": _notes(obj).rstrip()})
    rows = []
    for b in BRIDGES:
        f, veh = _frequencies(ctx.ours[b])
        rows.append([BRIDGE_NAMES[b], ", ".join(f"{x:.2f}" for x in f),
                     "; ".join(f"{k}: " + ", ".join(f"{x:.2f}" for x in v) for k, v in veh.items())])
    return {"notes": notes, "rows": rows, "size": _ic_size(ctx.ours[BRIDGES[0]]),
            "ic": r447_ic(SCENARIOS[BRIDGES[0]][0], "bounce_roll")}
