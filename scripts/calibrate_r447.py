#!/usr/bin/env python3
"""Calibrate the R-447 bridge models (Priest River, Devil's River) to the report's static numbers.

The calibration is bridge_sim.reports.validation.calibration (its docstring gives the derivation);
this entry point parses the options and passes it the engine's file loaders.

    .venv/bin/python scripts/calibrate_r447.py [--fit] [--write]
"""
import argparse
import functools
import sys

from bridge_sim.config import load_bridge, load_scenario, load_train
from bridge_sim.reports.validation import calibration
# Re-exported for the tests (test/test_r447_statics.py, test/test_validation_data.py).
from bridge_sim.reports.validation.calibration import (DEVILS, DEVILS_CURVE, DEVILS_PANELS, EQUAL_PANELS,  # noqa: F401
                                                       EQUAL_PANELS_CURVE, PRIEST, PRIEST_DEPTH_FT, TABLE7,
                                                       devils_geometry, make_spec, priest_geometry)

check_file = functools.partial(calibration.check_file, load_bridge=load_bridge)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fit", action="store_true", help="rerun the searches that chose the parameters")
    ap.add_argument("--write", action="store_true", help="rewrite the two bridge files from the parameters")
    args = ap.parse_args(argv)
    return calibration.run(args.fit, args.write, load_scenario, load_bridge, load_train)


if __name__ == "__main__":
    sys.exit(main())
