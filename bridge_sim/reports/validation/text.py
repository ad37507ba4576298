"""The jinja2 environment of the report's templates (templates/, package data).

Templates are Markdown with one convention: a line that starts with whitespace continues the line
before it (joined by one space), so that a long paragraph, which the document prints on one line,
is written over several. Numbers reach the prose only as data, through the filters of fmt.FILTERS;
test/test_validation_report.py checks that no template types one outside a reference (§5.1,
Table 7, section 10, ...)."""
import re
from functools import lru_cache

import jinja2
from jinja2.ext import Extension

from . import findings, fmt
from .sections import NUMBERED

CONTINUATION = re.compile(r"\n[ \t]+(?=\S)")


class Reflow(Extension):
    """Joins the continuation lines of a template's source (see the module's docstring), and keeps the
    line break after a line of text that ends with a block tag (trim_blocks would remove it)."""

    def preprocess(self, source, name, filename=None):
        lines = CONTINUATION.sub(" ", source).split("\n")
        return "\n".join(line + "\n" if line.rstrip().endswith("%}") and not line.lstrip().startswith("{%") else line
                         for line in lines)


@lru_cache(maxsize=None)
def environment():
    env = jinja2.Environment(loader=jinja2.PackageLoader("bridge_sim.reports.validation", "templates"),
                             extensions=[Reflow], trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True,
                             undefined=jinja2.StrictUndefined, autoescape=False)
    env.filters.update(fmt.FILTERS)
    env.globals.update(table=fmt.table, cause_data=findings.cause_data,
                       sec={name: k + 1 for k, name in enumerate(NUMBERED)})
    return env


def render(name, **data):
    """templates/<name>.md.j2 rendered with `data`."""
    return environment().get_template(f"{name}.md.j2").render(**data)


def macro(template, name):
    """A macro of a template, callable from Python (labels shared by the text and the plots)."""
    return getattr(environment().get_template(f"{template}.md.j2").module, name)


def document(parts):
    """The sections' texts joined: blocks separated by one blank line, one newline at the end."""
    return re.sub(r"\n{3,}", "\n\n", "\n\n".join(p.strip("\n") for p in parts)).strip() + "\n"
