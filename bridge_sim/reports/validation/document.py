"""docs/validation.md and docs/img/validation/ from the runs: each section's data (sections/), its
template (templates/<name>.md.j2), the summary computed last and printed after the header."""
import os
import sys
import time
from pathlib import Path

from . import text
from .context import Ctx
from .runs import run_all
from .sections import (changes, conclusions, differences, fine, header, histories, initial_conditions, inputs, method,
                       ranges, sensitivity, statics, summary, table7, tables)

# (template, the function computing its data), in the order the document prints them.
SECTIONS = (("header", header.data), ("summary", summary.data), ("method", method.data),
            ("initial_conditions", initial_conditions.data), ("inputs", inputs.data), ("statics", statics.data),
            ("tables", tables.data), ("trends", tables.trends), ("ranges", ranges.data), ("table7", table7.data),
            ("tension_side", table7.tension_side), ("conclusions", conclusions.data), ("fine", fine.data),
            ("histories", histories.data), ("sensitivity", sensitivity.data), ("changes", changes.data),
            ("differences", differences.data))
LAST = ("summary",)          # computed after the others: it reads their figures
IMG_BUDGET = 3_000_000      # bytes, docs/img/validation/


def render(ctx):
    """The document's text."""
    order = [s for s in SECTIONS if s[0] not in LAST] + [s for s in SECTIONS if s[0] in LAST]
    data = {name: compute(ctx) for name, compute in order}
    return text.document(text.render(name, **data[name]) for name, _ in SECTIONS)


def build(runs, run_paths, out_root, img_dir, doc_path, load_scenario, load_train):
    """Write the document and its images from the runs; returns the images' size in bytes."""
    img_dir, doc_path = Path(img_dir), Path(doc_path)
    if img_dir.exists():
        for f in img_dir.glob("*.png"):
            f.unlink()
    img_dir.mkdir(parents=True, exist_ok=True)
    doc_path.parent.mkdir(parents=True, exist_ok=True)
    rel_img = Path(os.path.relpath(img_dir.resolve(), doc_path.parent.resolve()))
    ctx = Ctx(runs, run_paths, load_scenario, load_train, img_dir, rel_img, out_root)
    doc_path.write_text(render(ctx))
    size = sum(f.stat().st_size for f in img_dir.glob("*.png"))
    if size > IMG_BUDGET:
        print(f"warning: {img_dir} holds {size / 1e6:.2f} MB (> {IMG_BUDGET / 1e6:.0f} MB)", file=sys.stderr)
    return size


def generate(out_root, doc_path, img_dir, workers, reuse, load_scenario, load_train):
    """Run (or, with reuse, read back) every sweep into out_root, then write the document and its images."""
    t0 = time.perf_counter()
    out_root = Path(out_root)
    out_root.mkdir(parents=True, exist_ok=True)
    print(f"sweeps into {out_root} ({workers} workers)" if reuse is not True else f"reusing {out_root}", flush=True)
    runs, run_paths = run_all(out_root, workers, reuse, load_scenario)
    t1 = time.perf_counter()
    size = build(runs, run_paths, out_root, img_dir, doc_path, load_scenario, load_train)
    t2 = time.perf_counter()
    print(f"wrote {doc_path} and {img_dir}/ ({size / 1e6:.2f} MB of PNG); "
          f"simulation {t1 - t0:.0f} s, document {t2 - t1:.0f} s, total {t2 - t0:.0f} s")
    return 0
