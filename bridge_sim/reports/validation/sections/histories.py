"""Section 9: time histories against the static influence line (the sweep report's plots, copied)."""
import shutil

from ....results import case_name
from ..r447 import BRIDGE_NAMES, BRIDGES, ICS
from ..runs import HISTORY_ITEMS, SCENARIOS


def _caption(ctx, b, path):
    """What a history plot shows, read from its name history_<what>_<id>_<speed>_<ic>.png, with the
    initial condition's label."""
    kind = "member" if path.name.startswith("history_member") else "node"
    iid = HISTORY_ITEMS[b][0 if kind == "member" else 1]
    rest = path.stem[len(f"history_{kind}_{iid}_"):]
    ic = next(ic for ic in ICS if rest.endswith("_" + case_name("", ic)))
    speed = rest[:-len(case_name("", ic)) - 1].replace("_", " ")
    return kind, f"{BRIDGE_NAMES[b]}: {kind} {iid} at {speed}, {ctx.ic_label[ic]}"


def data(ctx):
    """The plots are those of this run's sweep reports (<out>/<scenario>/plots/), copied to the images."""
    images = []
    for b in BRIDGES:
        plots = sorted((ctx.out_root / SCENARIOS[b][0] / "plots").glob("history_*.png"))
        if len(plots) != 2:
            raise SystemExit(f"{b}: expected two history plots in {ctx.out_root / SCENARIOS[b][0] / 'plots'}, "
                             f"found {[p.name for p in plots]}")
        for p in plots:
            kind, alt = _caption(ctx, b, p)
            name = f"{b}_history_{kind}.png"
            shutil.copyfile(p, ctx.img_dir / name)
            images.append((alt, (ctx.rel_img / name).as_posix()))
    return {"images": images}
