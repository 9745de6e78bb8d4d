"""bench/bench_dump.py on a small specimen: it runs both scripts per binary, and what it records
(per-dump CPU and wall times, the ratio to the first binary, the specimen) is what it measured."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_bench_dump_records_each_binarys_cost_per_dump(culsm_bin: Path, tmp_path: Path) -> None:
    out = tmp_path / "dump.json"
    subprocess.run([sys.executable, str(ROOT / "bench" / "bench_dump.py"), str(culsm_bin), str(culsm_bin),
                    "--particles", "2000", "--steps", "6", "--every", "2", "--repeat", "2", "--out", str(out)],
                   check=True, capture_output=True, text=True)
    result = json.loads(out.read_text())
    assert result["dumps"] == 4  # steps 0, 2, 4, 6
    assert 1900 <= result["particles"] <= 2100
    assert [r["binary"] for r in result["rows"]] == [str(culsm_bin)] * 2
    for row in result["rows"]:
        assert len(row["cpu_ms_per_dump"]) == len(row["wall_ms_per_dump"]) == 2
        assert all(math.isfinite(t) for t in row["cpu_ms_per_dump"] + row["wall_ms_per_dump"])
        assert math.isclose(row["median_cpu_ms"], sum(row["cpu_ms_per_dump"]) / 2)  # median of two
    assert result["rows"][0]["speedup_vs_first"] == 1.0


def test_bench_dump_refuses_a_dump_interval_past_the_run(culsm_bin: Path) -> None:
    proc = subprocess.run([sys.executable, str(ROOT / "bench" / "bench_dump.py"), str(culsm_bin), "--steps", "2",
                           "--every", "5"], capture_output=True, text=True)
    assert proc.returncode != 0
    assert "--every" in proc.stderr
