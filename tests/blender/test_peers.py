"""bench/peers.py --quick on one small scene: the table and the JSON are made for Celbound, Cycles and EEVEE
(EEVEE may instead report its error, an accepted outcome without a GPU). Speed is never asserted."""

from __future__ import annotations

import json
import subprocess
import sys

from .conftest import ROOT, needs_bpy

pytestmark = needs_bpy


def test_peers_quick_crowd(tmp_path):
    out_json = tmp_path / "peers.json"
    pictures = tmp_path / "pictures"
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "bench" / "peers.py"),
            "--quick",
            "--scenes",
            "crowd",
            "--json",
            str(out_json),
            "--pictures",
            str(pictures),
            "--timeout",
            "240",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    table = [line for line in proc.stdout.splitlines() if line.startswith("| crowd |")]
    assert any("Celbound exact" in line for line in table), proc.stdout
    assert any("Cycles Toon BSDF" in line for line in table), proc.stdout
    assert any("EEVEE" in line for line in table), proc.stdout

    data = json.loads(out_json.read_text())
    assert data["settings"]["width"] == 320 and data["settings"]["quick"] is True
    rows = {(r["renderer"], r["mode"]): r for r in data["rows"]}
    for key in (("celbound", "exact"), ("celbound", "off"), ("celbound", "paper"), ("cycles", "cycles")):
        assert key in rows and rows[key]["median_ms"] > 0, (
            key,
            data["results"].get(key[0], {}).get("errors"),
        )
    assert rows[("celbound", "exact")]["ratio_to_celbound_exact"] == 1.0
    eevee = [r for r in data["rows"] if r["renderer"] == "eevee"]
    assert len(eevee) == 1 and (eevee[0]["median_ms"] or eevee[0]["error"])

    # The same scene in every renderer: Blender's counts match the core's (blender_scenes.build checks the
    # recording; the add-on's export must give the core as many triangles over all instances).
    celbound = data["results"]["celbound"]["scenes"]["crowd"]
    for renderer in ("celbound", "cycles"):
        counts = data["results"][renderer]["scenes"]["crowd"]["counts"]
        assert counts["triangles"] == counts["core_triangles"] == celbound["counts"]["triangles"]
        assert counts["triangles_instanced"] == celbound["core_triangles_instanced"]
    assert (pictures / "crowd_celbound.png").stat().st_size > 0
    assert (pictures / "crowd_cycles.png").stat().st_size > 0
