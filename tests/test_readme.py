"""The README's Python examples run as written, and the output it shows is what they print
today (in a source tree; the examples that need a Dask cluster are left to test_dask)."""

from __future__ import annotations

import contextlib
import io
import pathlib
import re

import matplotlib

matplotlib.use("Agg")

README = pathlib.Path(__file__).parents[1] / "README.md"


def _examples() -> list[tuple[str, str | None]]:
    """(code, the output block shown right after it or None), in README order."""
    text = README.read_text(encoding="utf-8")
    out = []
    for m in re.finditer(r"```python\n(.*?)```\n(?:\n(?:prints\n\n)?```\n(.*?)```)?", text, re.S):
        out.append((m.group(1), m.group(2)))
    return out


def test_readme_examples_run_and_print_what_it_shows():
    if not README.is_file():  # the tests run outside the source tree: nothing to check
        return
    examples = _examples()
    assert len(examples) >= 5 and sum(shown is not None for _, shown in examples) >= 2
    namespace: dict[str, object] = {}
    for code, shown in examples:
        if "Client(" in code:
            continue
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            exec(compile(code, str(README), "exec"), namespace)  # noqa: S102
        if shown is not None:
            assert buf.getvalue() == shown, f"README shows\n{shown}\nthe code prints\n{buf.getvalue()}"
