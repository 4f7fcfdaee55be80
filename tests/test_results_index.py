"""docs/results/index.toml says which stored result is current: every path it names exists,
no result of a family with rounds is left out, superseded rounds live under history/ and its
README names each."""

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
    assert all(p.startswith("history/") for p in superseded) and not any(
        p.startswith("history/") for p in current
    )
    assert all(target not in superseded for target in superseded.values())  # replaced by a current one
    listed = {p.split("/")[0] for p in current} | {p.split("/")[1] for p in superseded}
    on_disk = {
        p.name for d in (RESULTS, RESULTS / "history") for p in d.iterdir() if p.name.startswith(FAMILIES)
    }
    assert on_disk - listed == set()
    readme = (RESULTS / "history" / "README.md").read_text()
    assert all(f"`{p.split('/', 1)[1]}`" in readme for p in superseded)
