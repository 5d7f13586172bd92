"""The README's Python example runs as written, from the project root."""

from __future__ import annotations

import os
import re
from pathlib import Path


def test_the_readme_example_runs(root: Path) -> None:
    text = (root / "README.md").read_text()
    section = text[text.index("## Python") :]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert blocks, "the README's Python section has an example"
    here = os.getcwd()
    os.chdir(root)
    try:
        scope: dict[str, object] = {}
        exec(compile(blocks[0], "README.md", "exec"), scope)
    finally:
        os.chdir(here)
    assert scope["plan"]["planner"] == "dp"  # type: ignore[index]
