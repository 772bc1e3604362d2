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
    # models, the segment tables, motion files and filters, analyze, the induced analysis, and
    # static optimisation.
    assert len(BLOCKS) == 8


@pytest.mark.parametrize("block", BLOCKS, ids=[f"block{i}" for i in range(len(BLOCKS))])
def test_readme_example_runs(block: str, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # an example may write a file
    exec(compile(block, str(README), "exec"), {})
