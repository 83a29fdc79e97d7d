"""The benchmark command works end to end (speed is never asserted: CI only proves the table is made)."""

from __future__ import annotations

import json
import subprocess
import sys


def test_bench_quick_prints_the_table_and_writes_json(tmp_path):
    out = tmp_path / "bench.json"
    run = subprocess.run(
        [sys.executable, "-m", "celbound.bench", "--quick", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    lines = [line for line in run.stdout.splitlines() if line.startswith("| ")]
    assert lines[0].startswith("| Scene") and len(lines) == 1 + 3  # header and one row per scene
    data = json.loads(out.read_text())
    rows = {r["scene"]: r for r in data["rows"]}
    assert set(rows) == {"pan", "layered", "crowd"}
    for r in rows.values():
        assert set(r["median_ms"]) == {"off", "exact", "exact_aa", "paper", "floor"}
        assert r["stats"]["exact_aa"]["pixels_antialiased"] > 0
        assert r["differing_pixels"]["exact"] == 0  # the contract, on every benchmark scene
        assert r["triangles"] > 0 and r["instances"] > 0
    assert data["pan_reuse"]["nodes_reused"] > 0


def test_speckle_table_is_made():
    """`python -m celbound.bench.speckle` (issue #15's islands against a converged reference), tiny."""
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "celbound.bench.speckle",
            "--scenes",
            "pan",
            "--width",
            "96",
            "--height",
            "54",
            "--reference-samples",
            "2",
            "--reference-seeds",
            "2",
            "--cache-variants",
            ";indirect_rays=16",
            "--objects",
            "2",
        ],  # fmt: skip
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    lines = [line for line in run.stdout.splitlines() if line.startswith("| ")]
    assert lines[0].startswith("| Scene") and "path 4" in lines[0]
    assert sum(line.startswith("| pan") for line in lines) == 2
    assert any(line.startswith("| default") for line in lines)
    assert any(line.startswith("| indirect_rays=16") for line in lines)


def test_against_times_two_builds_in_cpu_time():
    """`python -m celbound.bench.against` (scripts/bench_against.sh), here this build against itself: one
    row per scene and mode with the ratio, in CPU time with --cpu."""
    import os

    import celbound

    site = os.path.dirname(os.path.dirname(os.path.abspath(celbound.__file__)))
    run = subprocess.run(
        [sys.executable, "-m", "celbound.bench.against", "--old", site, "--label", "same", "--scene", "pan",
         "--modes", "floor", "--width", "64", "--height", "36", "--repeats", "1", "--cpu"],
        capture_output=True,
        text=True,
        timeout=600,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    lines = [line for line in run.stdout.splitlines() if line.startswith("| ")]
    assert "same CPU ms" in lines[0] and lines[1].startswith("| pan | floor |"), lines
    ratio = float(lines[1].rstrip(" |").split("|")[-1])
    assert ratio > 0.0
