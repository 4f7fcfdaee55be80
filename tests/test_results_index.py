"""docs/results/index.toml says which stored result is current: every path it names exists,
and no folder of a family with rounds is left out."""

import tomllib
from pathlib import Path

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"
FAMILIES = ("trail", "sweep", "unseen", "ablation", "looks", "calibration")


def test_every_result_of_a_family_with_rounds_is_current_or_superseded_by_one_that_exists():
    index = tomllib.loads((RESULTS / "index.toml").read_text())
    current = {p for v in index["current"].values() for p in ([v] if isinstance(v, str) else v)}
    superseded = index["superseded"]
    for path in current | set(superseded) | set(superseded.values()):
        assert (RESULTS / path).exists(), path
    listed = {p.split("/")[0] for p in current} | set(superseded)
    family = {p.name for p in RESULTS.iterdir() if p.name.startswith(FAMILIES)}
    assert family - listed == set()
    assert not current & set(superseded)  # nothing is both
    assert all(target not in superseded for target in superseded.values())  # replaced by a current one
