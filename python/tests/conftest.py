"""What the tests share: the workspace root, and the ``qosnav`` binary every
function is compared with (``QOSNAV_BIN``, or the release build, made here
when it is missing)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def qosnav_bin() -> Path:
    given = os.environ.get("QOSNAV_BIN")
    if given:
        return Path(given)
    binary = ROOT / "target" / "release" / "qosnav"
    if not binary.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-p", "qosnav", "--quiet"], cwd=ROOT, check=True
        )
    return binary


def run_cli(binary: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """The binary run from the workspace root, its output as text."""
    return subprocess.run(
        [str(binary), *args], cwd=ROOT, capture_output=True, text=True, check=False
    )
