"""The R-447 validation report (bridge_sim.reports.validation, scripts/validation_report.py).

* docs/validation.md regenerated from a clean run, into a temporary folder (--out, --doc, --img),
  equals the committed one byte for byte, every image is written, and the history plots are those
  of that run (not of results/validation/, which --out must not read).
* The templates type no number outside a reference (§5.1, Table 7, eq. 5, issue 9, ...): every
  number of the prose comes from the data.
* Every initial condition the document shows states its sense.
* Ties (the two trusses, equal in the model and ordered by floating-point noise) go to the first
  candidate, so the document does not depend on the noise.
* The package: no function over 60 lines; the templates are package data.
"""
import ast
import re
import subprocess
import sys
from pathlib import Path

from bridge_sim.reports.validation import r447, stats

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "bridge_sim" / "reports" / "validation"
TEMPLATES = PACKAGE / "templates"
DOC = ROOT / "docs" / "validation.md"
IMG = ROOT / "docs" / "img" / "validation"

# What a template may type with digits: references to the report (sections, tables, figures,
# equations, columns, its paragraphs A1..B2), to the issues, the report's name, the hash's name, and the two AREA formulas
# and the impact's definition, which are formulas, not figures.
REFERENCES = [r"§\d+(\.\d+)*", r"\bTables? \d+(–\d+)?( and \d+)?", r"\bFigures \d+–\d+", r"\beqs?\. \(?\d+\)?(–\d+)?",
              r"\b[Ii]ssue \d+", r"\bcolumn \d+", r"sha256", r"\b[Cc]onclusions? \d+(–\d+)?", r"R-447", r"r447", r"\b[AB][12]\b",
              re.escape("16 + 600/(L − 30) + 100/S"), re.escape("40 − 3L²/1600 + 100/S"), re.escape("max|Λd| − 1")]


def _prose(template_text):
    """A template without its expressions, statements and comments."""
    return re.sub(r"\{\{.*?\}\}|\{%.*?%\}|\{#.*?#\}", " ", template_text, flags=re.S)


def test_templates_type_no_numbers():
    found = {}
    for path in sorted(TEMPLATES.glob("*.md.j2")):
        prose = _prose(path.read_text())
        for pattern in REFERENCES:
            prose = re.sub(pattern, " ", prose)
        digits = [line.strip() for line in prose.splitlines() if re.search(r"\d", line)]
        if digits:
            found[path.name] = digits
    assert not found, f"numbers typed in the templates: {found}"


def test_the_check_sees_a_typed_number():
    prose = _prose("the hangers rise by {{ x | f2 }} points, 40 to 50 % (§4.3, Table 7)")
    for pattern in REFERENCES:
        prose = re.sub(pattern, " ", prose)
    assert re.findall(r"\d+", prose) == ["40", "50"]


def test_every_initial_condition_states_its_sense():
    text = DOC.read_text()
    shown = list(re.finditer(r"bounce [\d.]+ in \+ roll -?[\d.]+ rad", text))
    assert len(shown) > 30
    for m in shown:
        assert text[m.end():].startswith(" (R-447's sense, eq. 5: bounce down positive)"), text[m.start():m.end() + 60]
    for m in re.finditer(r"initial conditions (up|in) ", text):
        assert re.match(r"(R-447's sense \(eq\. 5: bounce down positive\)|the engine's sense \(bounce up positive\))",
                        text[m.end():]), text[m.start():m.end() + 60]
    # the scenarios' names of the initial conditions appear only as the key a scenario writes
    assert text.count("bounce_roll") == text.count("`initial_conditions: bounce_roll`") == 1


def test_ties_go_to_the_first_candidate():
    """Members 22 and 55 (the two trusses' diagonals, equal without initial conditions) give the same
    impact to the last bits or not, as the batching of the cases has it: the lower id is chosen either
    way. The built-in max picks the noise."""
    a = 56.90123456789
    for b in (a, a * (1 + 4e-16), a * (1 - 4e-16)):
        items = [(a, "22"), (b, "55")]
        assert stats.first_max(items, key=lambda x: x[0])[1] == "22"
    assert max([(a, "22"), (a * (1 + 4e-16), "55")], key=lambda x: x[0])[1] == "55"
    # a real difference still wins
    assert stats.first_max([(a, "22"), (a * (1 + 1e-6), "55")], key=lambda x: x[0])[1] == "55"


def test_report_data_section_4_3_is_the_texts():
    low, high = r447.HANGERS_MEASURED
    text = (ROOT / "config" / "r447" / "report_text.txt").read_text()
    assert f"Measured values for hangers, which included bending, were about {low} to {high}% higher" in text


def test_no_function_over_60_lines():
    long = []
    for path in sorted(PACKAGE.rglob("*.py")) + [ROOT / "scripts" / f"{n}.py" for n in
                                                  ("validation_report", "calibrate_r447", "r447_data")]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 > 60:
                long.append(f"{path.relative_to(ROOT)}:{node.name} ({node.end_lineno - node.lineno + 1} lines)")
    assert not long


def test_templates_are_package_data(tmp_path):
    """setup.py installs the templates with the package (build_py is what an install copies)."""
    out = tmp_path / "lib"
    subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib", str(out)], cwd=ROOT, check=True,
                   capture_output=True)
    built = sorted(p.name for p in (out / "bridge_sim" / "reports" / "validation" / "templates").glob("*"))
    assert built == sorted(p.name for p in TEMPLATES.glob("*.md.j2"))
    assert (out / "bridge_sim" / "reports" / "validation" / "sections" / "conclusions.py").is_file()


def test_regenerated_document_equals_the_committed_one(tmp_path):
    """A clean run (about 2 minutes with 2 workers) into a temporary folder writes the committed
    document byte for byte, and all its images."""
    out, docs = tmp_path / "results", tmp_path / "docs"
    proc = subprocess.run([sys.executable, str(ROOT / "scripts" / "validation_report.py"), "--workers", "2",
                           "--out", str(out), "--doc", str(docs / "validation.md"), "--img", str(docs / "img" / "validation")],
                          cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    new = (docs / "validation.md").read_bytes()
    if new != DOC.read_bytes():
        diff = [f"{a!r} | {b!r}" for a, b in zip(DOC.read_text().splitlines(), new.decode().splitlines()) if a != b]
        raise AssertionError(f"docs/validation.md differs from a clean run: {diff[:5]}")
    pngs = sorted(p.name for p in (docs / "img" / "validation").glob("*.png"))
    assert pngs == sorted(p.name for p in IMG.glob("*.png"))
    assert all((docs / "img" / "validation" / n).stat().st_size > 10_000 for n in pngs)
    linked = re.findall(r"\]\(img/validation/([^)]+\.png)\)", new.decode())
    assert sorted(linked) == pngs
    # the history plots are this run's (from --out), not those of results/validation/
    for bridge in r447.BRIDGES:
        runs = sorted((out / bridge / "plots").glob("history_*.png"))
        assert len(runs) == 2
        for p in runs:
            kind = "member" if p.name.startswith("history_member") else "node"
            assert (docs / "img" / "validation" / f"{bridge}_history_{kind}.png").read_bytes() == p.read_bytes()
