"""The sections of docs/validation.md: each module computes the data of its template
(templates/<name>.md.j2) from the context, in the order of ORDER, and may leave figures in ctx.S and
findings in ctx.findings for the sections after it; the summary is computed last and printed first."""

# The numbered sections (## n.), in order; the templates refer to them as sec.<name>.
NUMBERED = ("method", "inputs", "statics", "tables", "ranges", "table7", "conclusions", "fine", "histories",
            "sensitivity", "differences")
