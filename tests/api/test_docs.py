"""Every example of docs/python.md runs as written, from the repository's root."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "python.md").read_text(), re.S)


def test_the_page_has_its_examples():
    assert len(BLOCKS) >= 6
    first = BLOCKS[0].strip().splitlines()
    assert len(first) < 20 and "cegis.falsify(" in BLOCKS[0]  # a falsification in < 20 lines


@pytest.mark.parametrize("code", BLOCKS, ids=[f"example{i + 1}" for i in range(len(BLOCKS))])
def test_example_runs(code, monkeypatch):
    monkeypatch.chdir(ROOT)
    exec(compile(code, "docs/python.md", "exec"), {"__name__": "docs_python"})


def test_the_readme_example_of_the_api_runs(monkeypatch):
    readme = (ROOT / "README.md").read_text()
    (code,) = [b for b in re.findall(r"```python\n(.*?)```", readme, re.S) if "cegis.falsify(" in b]
    monkeypatch.chdir(ROOT)
    exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
