"""Reports generated from results (analysis layer): the R-447 validation report (validation/)."""
