"""The README's self-contained Python examples run as written, so the documentation cannot
drift from the package. Self-contained blocks start with their imports; the others continue
an earlier block and are not run on their own."""

from __future__ import annotations

import pathlib
import re

import pytest

README = pathlib.Path(__file__).resolve().parents[2] / "README.md"
BLOCKS = [b for b in re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S) if b.startswith("import ")]


def test_the_readme_has_its_runnable_examples() -> None:
    # The quick start, the mass matrix, moment arms and forward dynamics example, the subject
    # models, the segment tables, motion files and filters, analyze, the induced analysis,
    # static optimisation, and labelled arrays with dask.
    assert len(BLOCKS) == 9


@pytest.mark.parametrize("block", BLOCKS, ids=[f"block{i}" for i in range(len(BLOCKS))])
def test_readme_example_runs(block: str, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # an example may write a file
    exec(compile(block, str(README), "exec"), {})


def test_every_test_the_guarantees_name_exists() -> None:
    """The README's Guarantees section names the tests that hold each guarantee: they exist."""
    root = README.parent
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## Guarantees") : text.index("## Unique contributions")]
    named = re.findall(r"`([\w/]+\.(?:py|rs))(?:::(\w+))?`", section)
    assert len(named) >= 15
    for path, test in named:
        file = root / path if "/" in path else root / "python" / "tests" / path
        assert file.is_file(), path
        if test:
            assert re.search(rf"def {test}\(", file.read_text(encoding="utf-8")), f"{path}::{test}"
