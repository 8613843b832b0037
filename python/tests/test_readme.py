"""The README's Python examples, run as written: every ```python block of README.md, from
the repository's root (its paths are relative to it), each in a fresh namespace."""

import os
import re

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def python_blocks():
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as fh:
        text = fh.read()
    return re.findall(r"^```python\n(.*?)^```$", text, flags=re.S | re.M)


def test_the_readme_has_python_examples():
    assert len(python_blocks()) >= 1


def test_every_python_example_runs_as_written(monkeypatch):
    monkeypatch.chdir(ROOT)
    for block in python_blocks():
        exec(compile(block, "README.md (python block)", "exec"), {"__name__": "__readme__"})
