"""R-447's numbers, read from config/r447/report_data.yaml: bridge_sim.reports.validation.r447,
re-exported here for the tests that load this file (test/test_r447_statics.py)."""
from bridge_sim.reports.validation.r447 import (DATA, BRIDGES, ICS, KINDS, conclusion1,  # noqa: F401
                                                conclusion3_exceptions, node_ranges, ranges, raw, sec52, speeds,
                                                statics, table7, tables)
