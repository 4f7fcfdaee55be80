"""A researcher's own policy: plug-in specs, policy objects from Python, what a policy that is
not privileged is handed, and the example package through every walking benchmark."""

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from semloco.bench.field import run_field_bench
from semloco.bench.trail import run_trail_bench
from semloco.bench.unseen import run_unseen_bench
from semloco.envs.env import PRIVILEGED_INFO_KEYS
from semloco.policies import UserPolicy, as_policy, make_policy, policy_info
from semloco.policies.plugins import parse_plugin_spec

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
COLOUR = "semloco_examples.colour_rule:make"
TORCH = "semloco_examples.torch_model:make"
SHORT = {"repeats": 1, "max_episode_s": 2.0}


@pytest.fixture(autouse=True)
def examples_importable(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))


class Recorder:
    """A policy that keeps the ``info`` keys it was handed."""

    needs_image = False

    def __init__(self, privileged=False, name="recorder"):
        self.privileged, self.name = privileged, name
        self.seen: list[set[str]] = []

    def __call__(self, obs, info):
        self.seen.append(set(info))
        return np.array([0.5, 0.0, 2.8, 0.16, 0.29])


def test_a_plug_in_spec_names_a_factory_and_its_keyword_arguments():
    assert parse_plugin_spec("lab.pol:make?speed_mps=0.9&name=x&flags=[1,2]&on=true") == (
        "lab.pol",
        "make",
        {"speed_mps": 0.9, "name": "x", "flags": [1, 2], "on": True},
    )
    assert parse_plugin_spec("fixed-slow") is None and parse_plugin_spec("learned:/a/b.pt") is None
    policy = make_policy(f"{COLOUR}?green_speed_mps=0.45")
    assert isinstance(policy, UserPolicy) and policy.inner.green_speed_mps == 0.45
    assert (policy.needs_image, policy.image_size, policy.privileged) == (True, (106, 60), False)
    described = policy.describe()
    assert (
        described["spec"] == f"{COLOUR}?green_speed_mps=0.45"
        and described["kind"] == "semloco_examples.colour_rule"
    )
    assert len(described["checkpoint"]) == 16  # the module's source is digested: an edit walks runs again


def test_a_plug_in_spec_that_names_nothing_real_is_refused_by_name():
    cases = {
        "semloco_examples.nowhere:make": "module 'semloco_examples.nowhere' cannot be imported",
        "semloco_examples.colour_rule:nothing": "module 'semloco_examples.colour_rule' has no 'nothing'",
        f"{COLOUR}?bogus=1": r"make\(bogus=1\) failed: .*unexpected keyword argument 'bogus'",
        f"{COLOUR}?green": "after '\\?' give key=value pairs",
        f"{COLOUR}?a=1&a=2": "'a' is not a keyword or is given twice",
    }
    for spec, message in cases.items():
        with pytest.raises(ValueError, match=message):
            make_policy(spec)
    with pytest.raises(ValueError, match=r"module 'semloco_examples\.nowhere' cannot be imported"):
        run_trail_bench(["fixed-slow", "semloco_examples.nowhere:make"], trail="grass", **SHORT)


def test_a_factory_declares_its_policy_privileged_and_the_info_says_so(tmp_path, monkeypatch):
    (tmp_path / "peeking.py").write_text(
        textwrap.dedent(
            """
            import numpy as np

            def make():
                return lambda obs, info: np.array([0.5, 0.0, 2.8, 0.16, 0.29])

            make.privileged = True
            """
        )
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    assert policy_info("peeking:make").privileged and not policy_info(COLOUR).privileged


def test_a_policy_that_is_not_privileged_never_sees_the_simulators_truth():
    honest, peeking = Recorder(name="honest"), Recorder(privileged=True, name="peeking")
    report = run_trail_bench([honest, peeking], trail="grass", **SHORT)
    assert [r.policy for r in report.runs] == ["honest", "peeking"]
    assert [s.privileged for s in report.summary] == [False, True]
    # each run walked a copy of its object: what a policy is handed, called as a run calls it
    env_info = {key: 0.0 for key in (*PRIVILEGED_INFO_KEYS, "odom_y_m", "odom_heading_rad", "time_s")}
    obs = {"proprio": np.zeros(38, np.float32)}
    as_policy(honest)(obs, env_info)
    as_policy(peeking)(obs, env_info)
    assert honest.seen[-1] == {"odom_y_m", "odom_heading_rad", "time_s"}
    assert peeking.seen[-1] == set(env_info)


def test_objects_given_twice_by_one_name_and_bad_actions_are_refused():
    with pytest.raises(ValueError, match=r"policies \['recorder'\] are given twice"):
        run_trail_bench([Recorder(), Recorder()], trail="grass", **SHORT)
    broken = as_policy(lambda obs, info: [1.0, 0.0])
    with pytest.raises(ValueError, match=r"returned \[1\.0, 0\.0\]: a skill action is 5 finite numbers"):
        broken({"proprio": np.zeros(38)}, {})


def test_a_reset_that_takes_the_env_and_an_object_that_is_no_policy_are_refused():
    class Nosy(Recorder):
        def reset(self, env):
            self.env = env

    with pytest.raises(ValueError, match="reset\\(env\\) would hand the simulator"):
        as_policy(Nosy()).reset(object())
    as_policy(Nosy(privileged=True)).reset(object())  # a privileged one may look
    with pytest.raises(ValueError, match="an object of type int is no policy\\(obs, info\\) callable"):
        as_policy(3)


def test_the_example_policies_walk_the_trail_bench_as_objects_and_as_specs_and_resume(tmp_path):
    from semloco_examples.colour_rule import ColourRule

    policies = [ColourRule(green_speed_mps=0.55), f"{TORCH}?seed=1", "fixed-slow"]
    walked = []
    report = run_trail_bench(policies, trail="grass", out=tmp_path, progress=walked.append, **SHORT)
    assert [r.policy for r in report.runs] == ["colour-rule:0.55/1.2", f"{TORCH}?seed=1", "fixed-slow"]
    assert len(walked) == 3 and all(r.traversal_time_s >= 1.9 for r in report.runs)
    assert report.runs[0].mean_command_mps == pytest.approx(0.55)  # grass is green
    assert 0.5 <= report.runs[1].mean_command_mps <= 1.5  # the network's sigmoid range
    assert report.runs[0].checkpoint.startswith("obj-")  # an object is keyed by its pickle
    again = run_trail_bench(policies, trail="grass", out=tmp_path, progress=walked.append, **SHORT)
    assert len(walked) == 3 and again.runs == report.runs  # all three read back
    other = [ColourRule(green_speed_mps=0.55, grey_speed_mps=1.0), "fixed-slow"]
    run_trail_bench(other, trail="grass", out=tmp_path, progress=walked.append, **SHORT)
    assert len(walked) == 4  # the changed object (same name, other settings) is walked again


def test_the_example_policies_walk_the_unseen_and_field_benches(tmp_path):
    from semloco_examples.colour_rule import ColourRule

    unseen = run_unseen_bench([ColourRule(), f"{TORCH}?seed=2"], ("course_asphalt",), **SHORT)
    assert [row.policy for row in unseen.rows] == ["colour-rule:0.6/1.2", f"{TORCH}?seed=2"]
    assert unseen.rows[0].mean_speed_mps > 0.5  # asphalt is grey: the rule's fast speed
    field = tmp_path / "tiny.toml"
    field.write_text(
        'size_m = [10.0, 6.0]\ncell_m = 2.0\ndefault = "asphalt"\nstart = [2.0, 3.0]\ngoal = [8.0, 3.0]\n'
    )
    report = run_field_bench([ColourRule(), f"{TORCH}?seed=2"], [str(field)], **SHORT)
    assert [r.policy for r in report.runs] == ["colour-rule:0.6/1.2", f"{TORCH}?seed=2"]
    assert all(r.path_length_m > 0.5 for r in report.runs)


def test_the_cli_walks_a_plug_in_spec_in_worker_processes(tmp_path):
    from semloco.cli import main

    code = main(
        ["bench", "trail", "--trail", "course_asphalt", "--repeats", "1", "--workers", "2",
         "--policies", f"fixed-fast,{COLOUR}?grey_speed_mps=1.3", "--out", str(tmp_path), "--json"]
    )  # fmt: skip
    assert code == 0
    names = sorted(p.name for p in (tmp_path / "runs").glob("*.json"))
    assert len(names) == 2 and any(n.startswith("semloco_examples.colour_rule_make_grey") for n in names)


def test_a_script_without_a_main_guard_runs_a_bench_with_one_worker(tmp_path):
    script = tmp_path / "plain.py"
    script.write_text(
        "from semloco.bench.trail import run_trail_bench\n"
        "report = run_trail_bench(['fixed-fast'], trail='grass', max_episode_s=1.0)\n"
        "print('walked', len(report.runs))\n"
    )
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "walked 1" in done.stdout


def test_an_example_policy_runs_the_quick_paper_suite_by_its_spec_with_intervals_and_provenance(
    tmp_path, capsys
):
    from semloco.cli import main

    spec = f"{COLOUR}?grey_speed_mps=1.1"
    code = main(
        ["bench", "suite", "paper-v1", "--quick", "--policies", spec, "--out", str(tmp_path), "--json"]
    )
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["version"].startswith("paper-v1-quick+") and data["policies"] == [spec]
    (row,) = data["figures"]["trail"]["course_asphalt"]
    assert row["policy"] == spec and row["privileged"] is False
    assert row["time_min_low"] <= row["time_min"] <= row["time_min_high"]
    assert row["failures_per_km_low"] == 0.0 < row["failures_per_km_high"]  # the exact interval of none
    (unseen,) = data["figures"]["unseen"]
    assert unseen["trail"] == "course_dirt" and unseen["mean_speed_mps"] > 0.3
    cell = data["figures"]["sweep"]["asphalt"]["speeds"]["1.0"]
    assert cell["success_low"] < cell["success_rate"] <= cell["success_high"]
    stored = json.loads((tmp_path / "suite.json").read_text())
    made = stored["provenance"]
    assert made["command"] and made["written_utc"].startswith("20")  # the command line and when
    assert made["settings"]["version"] == data["version"] and made["versions"]["mujoco"]
    trail_made = json.loads((tmp_path / "trail" / "course_asphalt" / "trail.json").read_text())["provenance"]
    assert trail_made["settings"]["trail"] == "course_asphalt" and trail_made["settings"]["physics"]
