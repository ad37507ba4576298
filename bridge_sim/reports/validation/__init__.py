"""The R-447 validation report: docs/validation.md and docs/img/validation/ generated from the runs
of the R-447 scenarios (scripts/validation_report.py is its entry point).

One module per concept: r447 (the report's numbers and tables), calibration (the bridge models'
statics calibrated to them, scripts/calibrate_r447.py), runs (running the scenarios and their
variants), ours (our results indexed like the report's tables), stats (statistics and comparisons),
findings (what looks like errors in the report), plots, sections (the data of each section of the
document), text and templates/ (the prose, jinja2), document (the whole)."""
