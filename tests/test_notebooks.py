"""The documentation notebooks run, top to bottom, on a fresh kernel, and print what they say."""

import ast
import re
from pathlib import Path

import nbclient
import nbformat
import pytest

NOTEBOOKS = Path(__file__).parents[1] / "docs" / "notebooks"
SKILL_DT_S = 0.3325  # one env step (EnvTiming.skill_dt_s)


def _run(name: str, tmp_path) -> list[str]:
    """Execute the notebook; the text each code cell printed or returned, in order."""
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    texts = []
    for cell in (c for c in nb.cells if c.cell_type == "code"):
        parts = [o.get("text") or o.get("data", {}).get("text/plain", "") for o in cell.outputs]
        texts.append("".join(parts))
    return texts


def test_env_and_policies_notebook_walks_each_policy_at_its_speed(tmp_path):
    spaces, walks, _ = _run("01_env_and_policies.ipynb", tmp_path)
    assert ast.literal_eval(spaces) == ((120, 212, 3), (38,), "asphalt", "asphalt")
    rows = re.findall(r"^(\S+): ([\d.]+) m in ([\d.]+) s on (\w+), motor work (\d+) J", walks, re.M)
    assert [r[0] for r in rows] == ["fixed-slow", "oracle"], walks
    (_, slow_m, slow_s, _, slow_j), (_, oracle_m, oracle_s, _, oracle_j) = rows
    assert float(slow_s) == float(oracle_s) == round(6 * SKILL_DT_S, 1)
    # Fixed-Slow asks 0.5 m/s; the Oracle the safe speed of asphalt ahead (1.5 m/s)
    assert float(slow_m) == pytest.approx(0.5 * 6 * SKILL_DT_S, abs=0.25)
    assert float(oracle_m) > 2.5 * float(slow_m)
    assert int(oracle_j) > int(slow_j) > 0  # walking faster costs more motor work


def test_behaviour_cloning_notebook_learns_the_demonstrators_speed(tmp_path):
    data, mse, policy = _run("02_behaviour_cloning.ipynb", tmp_path)
    frames, mix = re.fullmatch(r"\((\d+), \{(.*)\}\)", data.strip()).groups()
    assert int(frames) == 12 and re.fullmatch(r"(np\.str_\()?'grass'\)?: 12", mix), data
    train_mse, val_mse = ast.literal_eval(mse)
    assert 0.0 <= train_mse < 0.05 and 0.0 <= val_mse < 0.05, mse  # the commands spread by a few cm/s
    speed, demonstrated, shape = ast.literal_eval(policy)
    assert speed == pytest.approx(demonstrated, abs=0.2) and shape == (60, 106), policy


def test_every_notebook_is_checked_here():
    checked = {"01_env_and_policies.ipynb", "02_behaviour_cloning.ipynb", "03_fields_and_navigation.ipynb"}
    assert {p.name for p in NOTEBOOKS.glob("*.ipynb")} == checked


def test_fields_notebook_builds_a_field_and_walks_it_to_the_goal(tmp_path):
    texts = _run("03_fields_and_navigation.ipynb", tmp_path)
    shape, classes, middle, lane = ast.literal_eval(texts[0])
    assert shape == (4, 8) and set(classes) == {"asphalt", "deep_grass"}
    assert (middle, lane) == ("deep_grass", "asphalt")
    rows = re.findall(r"^(\S+): goal reached (True|False) in ([\d.]+) s, (\d+) failures", texts[2], re.M)
    assert [r[0] for r in rows] == ["field-planner", "navigator"], texts[2]
    assert all(r[1] == "True" for r in rows), texts[2]
