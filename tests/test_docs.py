"""The documentation runs: the API walk-through (docs/api.md) executes block by block
and prints what the page shows, and the docstrings' examples pass as doctests."""

import contextlib
import doctest
import importlib
import io
import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parent.parent / "docs"
BLOCK = re.compile(r"```python\n(.*?)```(?:\s*```text\n(.*?)```)?", re.S)


def run_walkthrough(page: Path, directory: Path) -> list[tuple[str, str | None, str]]:
    """(code, the output the page shows or None, the output it printed) per block,
    run in order in one namespace inside ``directory``."""
    namespace: dict = {}
    out = []
    with contextlib.chdir(directory):
        for code, shown in BLOCK.findall(page.read_text()):
            printed = io.StringIO()
            with contextlib.redirect_stdout(printed):
                exec(compile(code, str(page), "exec"), namespace)
            out.append((code, shown or None, printed.getvalue()))
    return out


def test_the_api_walkthrough_runs_and_prints_what_it_shows(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    blocks = run_walkthrough(DOCS / "api.md", tmp_path)
    assert len(blocks) >= 8
    for code, shown, printed in blocks:
        if shown is not None:
            assert printed.strip() == shown.strip(), f"the block\n{code}\nprinted\n{printed}"
    assert (tmp_path / "two_moduli.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "module",
    [
        "nucdeform.model.quantities",
        "nucdeform.model.parameters",
        "nucdeform.model.analysis",
        "nucdeform.api",
        "nucdeform.mechanics.settings",
        "nucdeform.mechanics.geometry",
        "nucdeform.mechanics.events",
        "nucdeform.mechanics.linear",
        "nucdeform.validation",
        "nucdeform.verification.setups",
    ],
)
def test_the_docstring_examples_pass(module):
    failures, tried = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert tried > 0 and failures == 0
