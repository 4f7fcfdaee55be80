import argparse
import json
import re
from pathlib import Path

import pytest

from semloco.cli import main
from semloco.resources import a1_model_path, data_path

WALK_KEYS = {
    "mean_speed_mps",
    "mean_yaw_rate",
    "lateral_drift_m",
    "falls",
    "distance_m",
    "tick_ms_median",
    "tick_ms_p99",
    "realtime_factor",
}


CLI_DOC = Path(__file__).parents[1] / "docs" / "cli.md"


def test_walk_json_has_the_documented_keys(capsys):
    assert main(["walk", "--speed", "0.8", "--duration", "1.5", "--json", "--seed", "3"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out.keys() >= WALK_KEYS
    walk_section = CLI_DOC.read_text().split("## `semloco walk --json`")[1].split("\n## ")[0]
    undocumented = [k for k in out if f"`{k}`" not in walk_section]
    assert not undocumented, f"docs/cli.md does not list {undocumented}"
    assert out["falls"] == 0 and out["commanded_speed_mps"] == 0.8


def test_walk_accepts_every_documented_option(capsys):
    args = [
        "walk",
        "--speed",
        "0.5",
        "--yaw-rate",
        "0.2",
        "--duration",
        "1",
        "--push-n",
        "10",
        "--push-at",
        "0.5",
        "--payload-kg",
        "1",
        "--slope-deg",
        "5",
        "--friction",
        "0.6",
        "--model",
        str(a1_model_path()),
        "--seed",
        "1",
        "--json",
    ]
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["falls"] == 0


@pytest.mark.parametrize("value", ["nan", "inf", "fast"])
def test_walk_rejects_non_numeric_speed_before_any_work(value, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["walk", "--speed", value])
    assert exc.value.code == 2
    assert "--speed" in capsys.readouterr().err


def test_walk_with_a_model_missing_a_joint_fails_clearly(tmp_path, capsys):
    bad = tmp_path / "a1.xml"
    bad.write_text(a1_model_path().read_text().replace('"FR_hip_joint"', '"FR_abduction"'))
    assert main(["walk", "--duration", "0.1", "--model", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "FR_hip_joint" in err and "Traceback" not in err


def test_walk_with_a_bad_payload_names_it(capsys):
    assert main(["walk", "--duration", "0.1", "--payload-kg", "-3"]) == 2
    assert "payload_kg" in capsys.readouterr().err


def test_shipped_data_is_found():
    assert a1_model_path().is_file()
    for kind in ("assets", "envs", "train"):
        assert data_path(kind).is_dir()
    with pytest.raises(ValueError, match="unknown data kind"):
        data_path("weights")


def test_scenarios_file_with_unknown_key_is_rejected_by_name(tmp_path):
    from semloco.bench.scenarios import load_scenarios

    f = tmp_path / "s.toml"
    f.write_text('[[scenario]]\nname = "x"\nspeed_mps = 1.0\nsped_tolerance = 0.1\n')
    with pytest.raises(ValueError, match="sped_tolerance"):
        load_scenarios(f)


def test_shipped_scenarios_cover_the_acceptance_list():
    from semloco.bench.scenarios import load_scenarios

    names = {s.name for s in load_scenarios()}
    assert {
        "flat_0.5mps",
        "flat_1.5mps",
        "yaw_0.5radps",
        "push_30N_1mps",
        "payload_2kg_1mps",
        "ramp_10deg_0.5mps",
    } <= names


def test_bench_scenarios_runs_a_short_scenario(capsys):
    assert main(["bench", "scenarios", "--only", "payload_2kg_1mps", "--duration", "2.5", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["passed"] and report["scenarios"][0]["name"] == "payload_2kg_1mps"


def test_shipped_controller_recipe_equals_the_library_defaults():
    from semloco.config import load_toml
    from semloco.control import ControllerConfig
    from semloco.resources import data_path

    assert (
        load_toml(ControllerConfig, data_path("train") / "controller_gains.toml", "controller")
        == ControllerConfig()
    )


def test_controller_recipe_with_a_typo_names_the_key(tmp_path, capsys):
    f = tmp_path / "gains.toml"
    f.write_text("[controller.mpc]\nhorizon_stesp = 12\n")
    assert main(["walk", "--duration", "0.1", "--controller", str(f)]) == 2
    assert "mpc.horizon_stesp" in capsys.readouterr().err


@pytest.mark.parametrize("bench", ["wedges", "sweep", "trail"])
def test_bench_controller_file_with_a_typo_is_refused_before_any_walk(bench, tmp_path, capsys):
    f = tmp_path / "gains.toml"
    f.write_text("[controller.scheduler]\ncontact_lost_aftr_s = inf\n")
    assert main(["bench", bench, "--controller", str(f), "--json"]) == 2
    assert "scheduler.contact_lost_aftr_s" in capsys.readouterr().err


def test_controller_file_sets_a_nested_setting():
    from pathlib import Path

    from semloco.cli.args import controller_from_toml
    from semloco.control import ControllerConfig

    f = Path(__file__).parent / "data" / "controller_contact_off.toml"
    config = controller_from_toml(f)
    assert config.scheduler.contact_lost_after_s == float("inf")
    assert config.mpc == ControllerConfig().mpc and controller_from_toml(None) is None


def test_python_m_semloco_cli_prints_the_help():
    import subprocess
    import sys

    run = subprocess.run(
        [sys.executable, "-m", "semloco.cli", "--help"], capture_output=True, text=True, timeout=60
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("usage: semloco ")
    for command in ("walk", "bench", "terrains", "render", "emulate", "demo", "reproduce", "train"):
        assert command in run.stdout


def _imported_modules(path):
    import ast

    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield node.module
            yield from (f"{node.module}.{alias.name}" for alias in node.names)


def test_no_library_module_imports_the_cli_or_argparse():
    from pathlib import Path

    import semloco

    root = Path(semloco.__file__).parent
    offenders = [
        f"{path.relative_to(root)}: {name}"
        for path in sorted(root.rglob("*.py"))
        if root / "cli" not in path.parents
        for name in _imported_modules(path)
        if name == "argparse" or name == "semloco.cli" or name.startswith("semloco.cli.")
    ]
    assert offenders == []


def test_json_output_piped_into_a_reader_that_has_gone_ends_quietly():
    import subprocess
    import sys

    # `semloco terrains --json | head -c 0`: the reader closes the pipe before any output, so
    # every write hits a broken pipe
    writer = subprocess.Popen(
        [sys.executable, "-m", "semloco.cli", "terrains", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    writer.stdout.close()
    _, err = writer.communicate(timeout=120)
    assert b"Traceback" not in err and b"BrokenPipeError" not in err, err.decode()
    assert writer.returncode == 0


def _json_commands(parser: argparse.ArgumentParser, prefix: str = "semloco") -> list[str]:
    """Every (sub)command of ``parser`` that has a ``--json`` option, as typed."""
    found = [prefix] if any("--json" in a.option_strings for a in parser._actions) else []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found += _json_commands(sub, f"{prefix} {name}")
    return found


def test_every_json_output_has_its_keys_in_the_docs():
    from semloco.cli import build_parser

    commands = _json_commands(build_parser())
    assert len(commands) >= 15 and "semloco bench udp" in commands
    headings = [line for line in CLI_DOC.read_text().splitlines() if line.startswith("## ")]
    missing = [c for c in commands if not any(re.search(rf"`{c}[ `]", h) for h in headings)]
    assert not missing, f"docs/cli.md has no section for {missing}"
