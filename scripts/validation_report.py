#!/usr/bin/env python3
"""docs/validation.md: bridge_sim's numbers beside those of AAR report R-447 (1981).

Runs the four R-447 scenarios and their variants through bridge_sim.sweep into results/validation/
and writes docs/validation.md with its plots in docs/img/validation/. The report is
bridge_sim.reports.validation (its docstring lists the modules); this entry point parses the
options and passes it the engine's file loaders. Deterministic: the same inputs give the same
document (no dates or timings in it; test/test_validation_report.py regenerates it).

    .venv/bin/python scripts/validation_report.py [--workers 2] [--reuse | --resume] [--out DIR]

--reuse rebuilds the document from the results of an earlier run (<out>/*/entries.pkl) without
simulating, e.g. after editing only the templates; --resume keeps the runs an interrupted run
finished and makes the others. --doc and --img write the document and its images elsewhere.
"""
import argparse
import sys

from bridge_sim.config import load_scenario, load_train
from bridge_sim.reports.validation import document, paths
# Re-exported for the tests (test/test_validation_data.py).
from bridge_sim.reports.validation.findings import inconsistent_cells  # noqa: F401
from bridge_sim.reports.validation.r447 import (BRIDGES, CONCLUSION1, FAR_JOINT_OFFSET, ICS, KINDS,  # noqa: F401
                                                NODE_GROUPS, NODE_RANGES, RANGES, REPORT_MEMBERS, SPEEDS, TABLE7,
                                                TABLE_OF, TABLES, close_as_printed, report_impacts, tension_side_max)
from bridge_sim.reports.validation.stats import series_range  # noqa: F401


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--reuse", action="store_true", help="rebuild the document from <out>/*/entries.pkl")
    ap.add_argument("--resume", action="store_true", help="keep the runs an interrupted run finished, make the others")
    ap.add_argument("--out", default=str(paths.ROOT / paths.RESULTS), help="where the runs go (default: %(default)s)")
    ap.add_argument("--doc", default=str(paths.ROOT / paths.DOC), help="the document (default: %(default)s)")
    ap.add_argument("--img", default=str(paths.ROOT / paths.IMG), help="its images (default: %(default)s)")
    args = ap.parse_args(argv)
    reuse = "resume" if args.resume else args.reuse
    return document.generate(args.out, args.doc, args.img, args.workers, reuse, load_scenario, load_train)


if __name__ == "__main__":
    sys.exit(main())
