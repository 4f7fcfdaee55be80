"""Benchmarks on a real Ray cluster (a head node on loopback): the same results as local workers."""

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

# token authentication off in this process, the driver: Ray reads RAY_AUTH_MODE once, when it is
# imported (since 2.61, whose default is token authentication), so it is set before the import
os.environ["RAY_AUTH_MODE"] = "disabled"
ray = pytest.importorskip("ray")

from semloco.bench.trail import run_trail_bench  # noqa: E402
from semloco.cli import main  # noqa: E402

# on parallel workers (`make test`), both tests on one worker: one cluster (the module's fixture)
pytestmark = pytest.mark.xdist_group("ray")

RAY = Path(sys.executable).with_name("ray")
# small: two fixed policies, 2 s each, on the short mixed trail
POLICIES = ["fixed-slow", "fixed-fast"]
SMALL = {"trail": "mixed_short", "repeats": 1, "max_episode_s": 2.0}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def head_address(tmp_path_factory):
    """A one-node Ray cluster started as a user would (``ray start --head``), on 127.0.0.1."""
    port = _free_port()
    # token authentication off on both ends, whatever ~/.ray holds: `ray start` turns it on
    # where a token file exists (one is written by the first `ray.init()` of a local Ray), a
    # driver given an explicit address does not, and the two would not talk; this cluster
    # listens on 127.0.0.1 only
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0", "RAY_AUTH_MODE": "disabled"}
    # --block: the `ray start` process owns the cluster; ending it (by its pid) stops them all
    head = subprocess.Popen(
        [
            str(RAY),
            "start",
            "--head",
            "--block",
            f"--port={port}",
            "--node-ip-address=127.0.0.1",
            "--num-cpus=2",
            "--include-dashboard=false",
            "--object-store-memory=100000000",
            f"--temp-dir={tmp_path_factory.mktemp('ray')}",
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    address = f"127.0.0.1:{port}"
    try:
        _wait_until_up(head, port)
        yield address
    finally:
        ray.shutdown()
        head.terminate()
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            head.kill()
            head.wait()


def _wait_until_up(head: subprocess.Popen, port: int, timeout_s: float = 120.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if head.poll() is not None:
            raise RuntimeError(f"ray start exited with {head.returncode}: {head.stderr.read().decode()}")
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.5)
    raise RuntimeError(f"the Ray head did not listen on port {port} within {timeout_s:.0f} s")


def _without_wall_time(report) -> list[dict]:
    return [{k: v for k, v in run.to_json().items() if k != "wall_s"} for run in report.runs]


@pytest.fixture(autouse=True)
def _as_the_head(monkeypatch):
    monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")
    monkeypatch.setenv("RAY_AUTH_MODE", "disabled")


def test_trail_bench_on_a_ray_cluster_equals_one_local_worker(head_address, tmp_path):
    local = run_trail_bench(POLICIES, workers=1, out=tmp_path / "local", **SMALL)
    on_ray = run_trail_bench(POLICIES, ray_address=head_address, out=tmp_path / "ray", **SMALL)
    assert [r.policy for r in on_ray.runs] == POLICIES
    assert _without_wall_time(on_ray) == _without_wall_time(local)
    assert [s.to_json() for s in on_ray.summary] == [s.to_json() for s in local.summary]
    assert {p.name for p in (tmp_path / "ray" / "runs").iterdir()} == {
        p.name for p in (tmp_path / "local" / "runs").iterdir()
    }


def test_trail_bench_cli_runs_on_the_address_given_to_ray(head_address, tmp_path, capsys):
    trail = tmp_path / "short_grass.toml"  # a trail of the user's own, 4 m: small
    trail.write_text('[[segment]]\nterrain = "grass"\nlength_m = 4.0\n')
    args = ["bench", "trail", "--policies", "fixed-slow", "--trail", str(trail), "--json"]
    assert main([*args, "--ray", head_address, "--out", str(tmp_path / "ray")]) == 0
    on_ray = json.loads(capsys.readouterr().out)
    assert main([*args, "--workers", "1", "--out", str(tmp_path / "local")]) == 0
    local = json.loads(capsys.readouterr().out)
    for report in (on_ray, local):
        for run in report["runs"]:
            run.pop("wall_s")
        report.pop("wall_s")
    assert on_ray == local


def test_a_suite_gives_the_same_figures_serially_on_two_workers_and_on_ray(head_address, tmp_path):
    from semloco.bench.suite import run_suite

    suite = tmp_path / "small-v1.toml"
    suite.write_text(
        '[trail]\ntrails = ["mixed_short"]\nrepeats = 2\nmax_episode_s = 2.0\n'
        '[sweep]\nterrains = ["asphalt"]\nspeeds_mps = [1.5]\ntrials = 1\n'
    )
    serial = run_suite(suite, POLICIES, tmp_path / "serial")
    two = run_suite(suite, POLICIES, tmp_path / "two", workers=2)
    on_ray = run_suite(suite, POLICIES, tmp_path / "ray", ray_address=head_address)
    assert serial["version"] == two["version"] == on_ray["version"]
    assert serial["figures"] == two["figures"] == on_ray["figures"]
    assert len(serial["figures"]["trail"]["mixed_short"]) == 2
