"""The Python sources are formatted and lint-clean as pyproject.toml's [tool.ruff] says (ruff is pinned in
requirements-dev.txt): one ``ruff format`` style everywhere, no unused names or undefined ones."""

from __future__ import annotations

import subprocess
from pathlib import Path

from ruff.__main__ import find_ruff_bin

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ["python", "addon", "tests", "scripts", "bench"]


def _ruff(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([find_ruff_bin(), *args, *SOURCES], cwd=ROOT, capture_output=True, text=True)


def test_the_python_sources_are_formatted() -> None:
    result = _ruff("format", "--check")
    assert result.returncode == 0, (
        "run `.venv/bin/ruff format " + " ".join(SOURCES) + "`:\n" + result.stdout + result.stderr
    )


def test_the_python_sources_pass_the_linter() -> None:
    result = _ruff("check")
    assert result.returncode == 0, result.stdout + result.stderr
