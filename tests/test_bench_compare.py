"""The side-by-side harness (benchmarks/compare.py) and `semloco bench env --no-camera`.

No test here asserts a wall-clock value: the harness's figures live in its JSON and the docs.
"""

import importlib.util
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from semloco.cli import main

COMPARE_PY = Path(__file__).resolve().parents[1] / "benchmarks" / "compare.py"


@pytest.fixture(scope="module")
def compare():
    spec = importlib.util.spec_from_file_location("bench_compare", COMPARE_PY)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    yield module
    del sys.modules[spec.name]


@pytest.fixture
def git_repo(tmp_path):
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    repo = tmp_path / "repo"
    repo.mkdir()

    def git(*args):
        subprocess.run(
            ["git", "-c", "user.name=t", "-c", "user.email=t@t", "-C", str(repo), *args],
            check=True,
            capture_output=True,
        )

    git("init", "-q")
    (repo / "a.txt").write_text("a\n")
    git("add", "a.txt")
    git("commit", "-q", "-m", "one")
    return repo


def _rep(tree, repeat, **values):
    return {"tree": tree, "repeat": repeat, "group": "tick", "values": values}


def test_summarize_gives_medians_and_new_over_old_ratios(compare):
    raw = [
        _rep("old", 0, tick_ms_median=1.0, realtime_factor=2.0),
        _rep("new", 0, tick_ms_median=0.4, realtime_factor=5.0),
        _rep("old", 1, tick_ms_median=3.0, realtime_factor=2.0),
        _rep("new", 1, tick_ms_median=0.6, realtime_factor=4.0),
        _rep("old", 2, tick_ms_median=2.0, realtime_factor=3.0),
        _rep("new", 2, tick_ms_median=0.5, realtime_factor=6.0),
    ]
    summary = compare.summarize(raw)
    assert list(summary) == ["tick_ms_median", "realtime_factor"]  # figures not measured are left out
    tick = summary["tick_ms_median"]
    assert tick["old"] == [1.0, 3.0, 2.0] and tick["new"] == [0.4, 0.6, 0.5]
    assert tick["old_median"] == 2.0 and tick["new_median"] == 0.5
    assert tick["ratio"] == pytest.approx(0.25)
    assert summary["realtime_factor"]["ratio"] == pytest.approx(2.5)
    assert summary["realtime_factor"]["better"] == "higher" and tick["better"] == "lower"
    table = compare.format_table(summary)
    assert "| tick_ms_median | ms | 2 | 0.5 | 0.25 | lower |" in table


def test_summarize_gives_no_ratio_when_a_tree_has_no_value(compare):
    summary = compare.summarize([_rep("old", 0, trail_wall_s=30.0)])
    assert summary["trail_wall_s"]["new_median"] is None and summary["trail_wall_s"]["ratio"] is None
    assert "| trail_wall_s | s | 30 | - | - | lower |" in compare.format_table(summary)


def test_a_bad_ref_is_an_error_naming_it(compare, git_repo):
    with pytest.raises(ValueError, match=r"REF 'no-such-ref' is not a commit"):
        compare.resolve_ref(git_repo, "no-such-ref")
    sha = compare.resolve_ref(git_repo, "HEAD")
    assert len(sha) == 40


def test_the_command_line_rejects_a_bad_ref_naming_it(capsys):
    done = subprocess.run(
        [sys.executable, str(COMPARE_PY), "--ref", "no-such-ref-xyz", "--out", "/dev/null"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert "REF 'no-such-ref-xyz' is not a commit" in done.stderr


def test_only_accepts_known_groups_and_names_the_unknown(compare):
    assert compare.parse_groups("trail, tick,tick") == ["trail", "tick"]
    with pytest.raises(ValueError, match=r"'bogus'"):
        compare.parse_groups("tick,bogus")
    with pytest.raises(ValueError, match="choose from"):
        compare.parse_groups(",")


def test_the_ref_worktree_is_made_once_then_reused(compare, git_repo, tmp_path):
    sha = compare.resolve_ref(git_repo, "HEAD")
    build = tmp_path / "build"
    path = compare.ref_worktree(git_repo, sha, build)
    assert path == build / f"ref-{sha[:12]}" and (path / "a.txt").read_text() == "a\n"
    assert compare.ref_worktree(git_repo, sha, build) == path
    (path / "a.txt").write_text("edited\n")
    with pytest.raises(ValueError, match="not a clean checkout"):
        compare.ref_worktree(git_repo, sha, build)


def test_the_new_sha_says_dirty_when_the_tree_is(compare, git_repo):
    sha = compare.checkout_sha(git_repo)
    assert len(sha) == 40
    (git_repo / "a.txt").write_text("b\n")
    assert compare.checkout_sha(git_repo) == sha + "+dirty"


def test_every_group_has_a_command_reporting_json(compare, tmp_path):
    settings = compare.QUICK
    for group in compare.GROUPS:
        argv = compare.group_argv(group, settings, tmp_path)
        assert argv[0] in ("-m", "-c")
        if argv[0] == "-m":
            assert argv[-1] == "--json"
    assert str(tmp_path / "trail") in compare.group_argv("trail", settings, tmp_path)
    with pytest.raises(ValueError, match="'nope'"):
        compare.group_argv("nope", settings, tmp_path)


def test_bench_env_no_camera_reports_the_documented_keys(capsys):
    args = ["bench", "env", "--no-camera", "--steps", "2", "--resets", "1", "--json"]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    keys = {"step_ms_median", "step_ms_p90", "reset_s_median", "reset_s_max", "build_s", "realtime_factor"}
    assert out.keys() >= keys
    assert out["camera"] is False and out["steps"] == 2 and out["resets"] == 1


def test_the_no_camera_snippet_times_steps_of_this_tree(compare):
    done = subprocess.run(
        [sys.executable, "-c", compare.NO_CAMERA_SNIPPET, "mixed_short", "2"],
        capture_output=True,
        text=True,
        check=True,
    )
    out = json.loads(done.stdout.splitlines()[-1])
    assert out["steps"] == 2 and isinstance(out["step_ms_median"], float)
