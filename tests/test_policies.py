import numpy as np
import pytest

from semloco.bench.trail import run_trail_bench
from semloco.bench.trail_report import path_plot
from semloco.cli import main
from semloco.control import GaitSelector, Skill
from semloco.control.gait import GaitParams
from semloco.policies import (
    REGISTRY,
    FixedSpeed,
    LearnedSpeed,
    display_name,
    from_callable,
    make_policy,
    policy_info,
)

OBS = {
    "image": np.zeros((240, 424, 3), np.uint8),
    "proprio": np.r_[np.zeros(24), 1.0, np.zeros(13)].astype(np.float32),
}
INFO = {"x_m": 3.0, "y_m": 0.2, "odom_y_m": 0.2, "odom_heading_rad": 0.0, "max_safe_speed_ahead_mps": 1.25}


def test_named_policies_choose_the_papers_speeds_and_gaits():
    sel = GaitSelector()
    slow = make_policy("fixed-slow")(OBS, INFO)
    assert slow[0] == 0.5 and slow[2] == pytest.approx(sel.gait(0.5).stepping_frequency_hz)
    assert slow[1] < 0  # steers back towards y = 0 (by the odometry)
    assert make_policy("fixed-fast")(OBS, INFO)[0] == 1.5
    assert make_policy("fixed:1.2")(OBS, INFO)[0] == pytest.approx(1.2)
    assert make_policy("oracle")(OBS, INFO)[0] == 1.25
    learned = lambda image: 1.3  # noqa: E731
    speed_only = LearnedSpeed("s", learned, "speed-only")(OBS, INFO)
    assert speed_only[0] == pytest.approx(1.3) and speed_only[2] == pytest.approx(
        sel.gait(1.0).stepping_frequency_hz
    )
    gait_only = LearnedSpeed("g", learned, "gait-only")(OBS, INFO)
    assert gait_only[0] == pytest.approx(0.8) and gait_only[2] == pytest.approx(
        sel.gait(1.3).stepping_frequency_hz
    )
    full = from_callable(learned)(OBS, INFO)
    assert full[0] == pytest.approx(1.3) and full[3] == pytest.approx(sel.gait(1.3).swing_height_m)
    skill = from_callable(lambda obs: Skill(0.7, 0.1, GaitParams(3.0, 0.15, 0.28)), returns="skill")(
        OBS, INFO
    )
    np.testing.assert_allclose(skill, [0.7, 0.1, 3.0, 0.15, 0.28], rtol=1e-6)
    assert isinstance(make_policy("fixed-mean"), FixedSpeed)


def test_bad_policy_names_and_checkpoints_fail_clearly(tmp_path):
    with pytest.raises(ValueError, match="unknown policy 'fast'"):
        make_policy("fast")
    with pytest.raises(ValueError, match="fixed:SPEED needs a number"):
        make_policy("fixed:quick")
    (tmp_path / "x.pt").write_bytes(b"junk")
    with pytest.raises(ValueError, match="not a readable checkpoint"):
        make_policy(f"learned:{tmp_path / 'x.pt'}")


def test_trail_bench_gives_the_same_numbers_with_two_workers_and_resumes(tmp_path):
    kw = {"trail": "grass", "repeats": 1, "max_episode_s": 3.0}
    serial = run_trail_bench(["fixed-slow", "oracle"], workers=1, out=tmp_path / "a", **kw)
    parallel = run_trail_bench(["fixed-slow", "oracle"], workers=2, out=tmp_path / "b", **kw)
    strip = lambda rep: [{k: v for k, v in r.to_json().items() if k != "wall_s"} for r in rep.runs]  # noqa: E731
    assert strip(serial) == strip(parallel)
    assert serial.runs[0].energy_j > 0 and serial.runs[0].traversal_time_s >= 2.9
    for name in ("trail.json", "trail.csv", "trail.md", "trail_paths.png", "trail_paths.svg"):
        assert (tmp_path / "a" / name).exists()
    walked = []  # progress is called for each run walked anew, not for a stored one
    again = run_trail_bench(
        ["fixed-slow", "oracle"], workers=1, out=tmp_path / "a", progress=walked.append, **kw
    )
    assert strip(again) == strip(serial) and walked == []  # resumed: both runs read back
    rows = path_plot(serial).axes
    assert [ax.get_title(loc="left").split(" · ")[0] for ax in rows] == ["fixed-slow", "oracle"]


def test_trail_bench_cli_rejects_bad_input_before_work(tmp_path, capsys):
    assert main(["bench", "trail", "--policies", "fixed-slow,warp", "--out", str(tmp_path)]) == 2
    assert "unknown policy 'warp'" in capsys.readouterr().err
    assert main(["bench", "trail", "--trail", "moon", "--out", str(tmp_path)]) == 2
    assert "unknown trail 'moon'" in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()


def test_ray_without_ray_installed_is_a_clear_error(tmp_path, capsys):
    try:
        import ray  # noqa: F401

        pytest.skip("ray is installed here")
    except ImportError:
        pass
    assert (
        main(
            [
                "bench",
                "trail",
                "--policies",
                "fixed-slow",
                "--trail",
                "grass",
                "--ray",
                "--out",
                str(tmp_path),
            ]
        )
        == 2
    )
    assert "pip install 'semloco[ray]'" in capsys.readouterr().err


def test_reproduce_rejects_bad_checkpoints_and_data_folders_before_work(tmp_path, capsys):
    out = tmp_path / "reproduce"
    assert main(["reproduce", "--segmentation", str(tmp_path / "nope.pt"), "--out", str(out)]) == 2
    assert "no such checkpoint file" in capsys.readouterr().err
    (tmp_path / "bad.pt").write_text("garbage")
    assert main(["reproduce", "--segmentation", str(tmp_path / "bad.pt"), "--out", str(out)]) == 2
    assert "not a readable checkpoint" in capsys.readouterr().err
    assert main(["reproduce", "--rugd", str(tmp_path), "--out", str(out)]) == 2
    assert "not a RUGD folder" in capsys.readouterr().err
    assert not out.exists()


def test_only_policies_that_read_the_image_ask_for_camera_frames():
    for name in ("fixed-slow", "fixed-fast", "fixed:1.2", "oracle", "demonstrator"):
        assert make_policy(name).needs_image is False, name
    assert LearnedSpeed("s", lambda image: 1.0).needs_image is True
    assert from_callable(lambda obs: Skill(0.5, 0.0, GaitParams(2.0, 0.1, 0.28)), returns="skill").needs_image


@pytest.fixture(scope="module")
def small_checkpoint(tmp_path_factory):
    """A speed-policy checkpoint for 64×48 frames (untrained: only its loading matters)."""
    from semloco.perception.fchardnet import FCHarDNet
    from semloco.perception.policy import SpeedPolicy
    from semloco.perception.speed_head import SpeedHead

    path = tmp_path_factory.mktemp("ckpt") / "policy.pt"
    return SpeedPolicy(FCHarDNet(), SpeedHead(), "hidden", image_size=(64, 48)).save(path)


def test_every_built_in_kind_builds_a_policy_that_agrees_with_its_registry_entry(small_checkpoint, tmp_path):
    sweep = tmp_path / "sweep.json"
    sweep.write_text(
        '{"runs": [{"terrain": "grass", "speed_mps": 0.5, "success": true, "x_m": 5, "time_s": 10}]}'
    )
    arguments = {"CKPT": str(small_checkpoint), "SPEED": "1.2", "SWEEP_JSON": str(sweep)}
    for kind in REGISTRY.kinds():
        specs = (
            [kind.name] if kind.argument is None else [f"{kind.name}:{arguments[kind.argument.placeholder]}"]
        )
        if kind.argument is not None and kind.argument.optional:
            specs.append(kind.name)
        for spec in specs:
            described = make_policy(spec).describe()
            assert described["spec"] == spec and described["kind"] == kind.name, spec
            assert described["privileged"] is kind.privileged, spec
            assert described["paper_key"] == kind.paper_key, spec


def test_a_learned_policy_describes_its_checkpoint_and_asks_for_its_frame_size(small_checkpoint):
    import hashlib

    for kind in ("learned", "speed-only", "navigator", "straight-to-goal", "planner-route"):
        policy = make_policy(f"{kind}:{small_checkpoint}")
        assert policy.image_size == (64, 48) and policy.needs_image, kind
    described = make_policy(f"fully-adaptive:{small_checkpoint}").describe()
    assert described == {
        "spec": f"fully-adaptive:{small_checkpoint}",
        "display_name": "fully-adaptive:policy.pt",
        "kind": "fully-adaptive",
        "privileged": False,
        "needs_image": True,
        "checkpoint": hashlib.sha256(small_checkpoint.read_bytes()).hexdigest()[:16],
        "paper_key": "learned",
    }
    assert make_policy("oracle").image_size == (424, 240)


def test_policy_names_are_known_without_building_the_policy():
    info = policy_info("learned:/nowhere/runs/policy.pt")  # no such file: nothing is read
    assert (info.kind, info.argument, info.paper_key, info.display_name) == (
        "learned",
        "/nowhere/runs/policy.pt",
        "learned",
        "learned:policy.pt",
    )
    assert info.checkpoint_digest() == ""
    assert policy_info("fixed:1.2").display_name == "fixed:1.2" and policy_info("fixed:1.2").paper_key is None
    assert policy_info("planner-route:p.pt").privileged and not policy_info("navigator:p.pt").privileged
    assert display_name("field-planner:/a/b/sweep.json") == "field-planner:sweep.json"
    assert display_name("warp-drive:/a/b.pt") == "warp-drive:/a/b.pt"  # a stored name of another version


def test_a_misused_known_name_says_what_is_wrong():
    with pytest.raises(ValueError, match="'learned': give the checkpoint path after ':' \\(learned:CKPT\\)"):
        make_policy("learned")
    with pytest.raises(ValueError, match="'oracle:fast': oracle takes nothing after ':'"):
        make_policy("oracle:fast")
    with pytest.raises(ValueError, match=r"known: fixed-slow, .*fixed:SPEED, .*field-planner:SWEEP_JSON"):
        make_policy("warp")


def test_a_resolver_added_to_a_registry_names_specs_its_kinds_do_not():
    from semloco.policies import PolicyKind, PolicyRegistry

    registry = PolicyRegistry()
    cruise = PolicyKind("cruise", lambda request: FixedSpeed(request.spec, 0.9), "0.9 m/s")
    registry.register(cruise)
    registry.add_resolver(
        lambda spec: (cruise, spec) if spec.startswith("my.module:") else None, ("MODULE:NAME",)
    )
    policy = registry.build("my.module:cruise")
    assert policy.speed_mps == 0.9 and policy.describe()["spec"] == "my.module:cruise"
    with pytest.raises(ValueError, match="known: cruise, MODULE:NAME"):
        registry.build("other")
    with pytest.raises(ValueError, match="registered already"):
        registry.register(cruise)


def test_a_users_function_describes_itself_as_a_callable():
    speed = from_callable(lambda image: 1.0, name="mine").describe()
    skill = from_callable(lambda obs: Skill(0.5, 0.0, GaitParams(2.0, 0.1, 0.28)), returns="skill").describe()
    assert (speed["kind"], speed["spec"], skill["kind"]) == ("callable", "mine", "callable")
    assert LearnedSpeed("s", lambda image: 1.0, "gait-only").describe()["kind"] == "gait-only"


def test_a_speed_outside_the_envs_range_is_clipped_with_one_warning_naming_the_policy():
    obs = {"image": np.zeros((240, 424, 3), np.uint8), "proprio": np.r_[np.zeros(24), 1.0, np.zeros(13)]}
    policy = from_callable(lambda image: 2.6, name="eager")
    with pytest.warns(
        UserWarning, match=r"policy 'eager' asked for 2\.6 m/s, outside .*\[0, 2\] m/s"
    ) as seen:
        first = policy(obs, {})
        second = policy(obs, {})
    assert len(seen) == 1
    assert first[0] == second[0] == 2.0
