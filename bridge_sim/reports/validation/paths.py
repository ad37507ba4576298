"""Where the validation report reads and writes: a checkout of the repository (the report is a
development tool: it reads config/ and writes docs/ and results/ of the tree it is run in)."""
import hashlib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
CONFIG = ROOT / "config"
SCENARIOS = CONFIG / "scenarios"
REPORT_DATA = CONFIG / "r447" / "report_data.yaml"
# The defaults, relative to ROOT (the document names them as such whatever --out is given).
RESULTS = Path("results") / "validation"
DOC = Path("docs") / "validation.md"
IMG = Path("docs") / "img" / "validation"


def scenario(name):
    """config/scenarios/<name>.yaml."""
    return SCENARIOS / f"{name}.yaml"


def rel(path):
    """A path inside the checkout, relative to its root."""
    return Path(path).resolve().relative_to(ROOT)


def sha(path):
    """The first 12 hex digits of a file's sha256."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:12]
