"""The kept fuzz corpora (tests/fuzz/corpus/, grown by `make fuzz`: libFuzzer with AddressSanitizer
and UBSan) and the malformed-input cases, replayed through the parsers by the replay build of the
fuzz targets; ctest replays them under the sanitizers too. Here they are counted for the table."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest
from fault_tally import RecordProperty, tally
from faults_support import REPO, crashed

TARGETS = ("fuzz_data_file", "fuzz_script")


@pytest.mark.parametrize("target", TARGETS)
def test_fuzz_corpus_replays_without_a_crash(target: str, culsm_bin: Path, record_property: RecordProperty) -> None:
    tried = "the kept libFuzzer corpora of the data-file and script parsers, and the malformed-input cases, replayed"
    binary = culsm_bin.parents[1] / "tests" / "fuzz" / target
    if not binary.is_file():
        tally(record_property, "fuzz corpus", tried, cases=0, skipped=f"no {binary.name} in the build")
        pytest.skip(f"{binary} not built")
    corpus, malformed = REPO / "tests" / "fuzz" / "corpus" / target, REPO / "tests" / "culsm" / "malformed"
    expected = sum(1 for d in (corpus, malformed) for p in d.iterdir() if p.is_file())
    res = subprocess.run([str(binary), str(corpus), str(malformed)], capture_output=True, text=True, timeout=300,
                         check=False)
    m = re.search(r"replayed (\d+) inputs", res.stdout)
    replayed = int(m[1]) if m else 0
    tally(record_property, "fuzz corpus", tried, cases=replayed, crashes=int(crashed(res.returncode, res.stderr)))
    assert res.returncode == 0 and replayed == expected, f"exit {res.returncode}: {res.stderr[-2000:]}"
