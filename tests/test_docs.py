"""The documentation the code and the README point to exists: every ``docs/NAME.md §N``
cited names a section of that file, and the generated output table is current."""

from __future__ import annotations

import pathlib
import re

from trackpressure import _core, _tablegen

ROOT = pathlib.Path(__file__).parents[1]
CITE = re.compile(r"(docs/[\w.-]+\.md) ?§ ?(\d+(?:\.\d+)*)")


def _sources() -> list[pathlib.Path]:
    files = [ROOT / "README.md"]
    for folder, pattern in (("rust", "*.rs"), ("python", "*.py"), ("python", "*.pyi"), ("tests", "*.py"),
                            ("benches", "*.py"), ("docs", "*.md")):  # fmt: skip
        files += sorted((ROOT / folder).rglob(pattern))
    return [f for f in files if "target" not in f.parts]


def test_every_cited_docs_section_exists():
    if not (ROOT / "docs").is_dir():  # the tests run outside the source tree: nothing to check
        return
    cited = 0
    for path in _sources():
        for doc, section in CITE.findall(path.read_text(encoding="utf-8")):
            target = ROOT / doc
            assert target.is_file(), f"{path.relative_to(ROOT)} cites {doc}, which does not exist"
            level = "#" * (section.count(".") + 2)
            heading = re.compile(rf"^{level} {re.escape(section)}\.? ", re.MULTILINE)
            assert heading.search(target.read_text(encoding="utf-8")), (
                f"{path.relative_to(ROOT)} cites {doc} §{section}, which has no such section"
            )
            cited += 1
    assert cited > 20  # the pattern finds the citations (a typo in it must not pass silently)


def test_output_docs_are_up_to_date():
    """docs/outputs.md is what the generator renders from the core's output tables."""
    docs = ROOT / "docs" / "outputs.md"
    if not docs.parent.is_dir():
        return
    tables = {m: _core.output_table(m) for m in ("periodic", "general")}
    assert docs.read_text() == _tablegen.render_outputs_docs(tables)
