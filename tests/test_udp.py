"""The UDP link against the emulator. Every socket here is on 127.0.0.1."""

import json
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import realtime
from semloco.bench.udp_link import format_udp, run_udp_bench
from semloco.robot import MotorCommand, RobotState
from semloco.robot.udp.client import A1UdpRobot, ClientSafety, RobotLinkError, parse_robot_url
from semloco.robot.udp.wire import decode_command, encode_command, encode_state
from semloco.sim.udp_emulator import A1Emulator, Faults

LOOPBACK = "127.0.0.1"


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((LOOPBACK, 0))
        return s.getsockname()[1]


def _emulator(port: int, *args: str, duration: float = 20.0) -> subprocess.Popen:
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "semloco.cli",
            "emulate",
            "--port",
            str(port),
            "--duration",
            str(duration),
            *args,
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    proc.stderr.readline()  # "emulating an A1 on ...": the socket is bound
    return proc


def test_robot_url_parsing():
    assert parse_robot_url("udp://127.0.0.1:9000") == (("127.0.0.1", 9000), 0)
    assert parse_robot_url("udp://127.0.0.1:9000?local_port=8080")[1] == 8080
    with pytest.raises(ValueError, match="udp://HOST:PORT"):
        parse_robot_url("tcp://127.0.0.1:9000")


# stand-up (1.5 s) and settle (1 s) at 2.5 ms, then the walk; closing damps 5 times
STAND_AND_SETTLE_TICKS = 1000
CLOSING_DAMPS = 5
# the closed-loop tests check the walk and the link's counts, not its real-time margin (that is
# `semloco bench udp`, and the watchdog has its own test): a 0.5 s watchdog lets them pass on a
# machine too busy to keep the 400 Hz link in real time
BUSY_MACHINE_WATCHDOG_S = 0.5


def _assert_clean_link(r: dict, walk_s: float) -> None:
    """Counts and order over loopback: every command the client sent reached the emulator,
    every state the client kept was newer than the last, none was garbled or foreign."""
    link, emulator = r["link"], r["emulator"]
    walk_ticks = round(walk_s / 0.0025)
    # one command a tick, plus at least one damping command sent while waiting for a first state
    assert link["sent"] >= STAND_AND_SETTLE_TICKS + walk_ticks + CLOSING_DAMPS + 1, link
    assert emulator["received"] == link["sent"] and emulator["rejected"] == 0, (emulator, link)
    assert link["stale"] == 0 and link["rejected_decode"] == 0 and link["rejected_source"] == 0, link
    assert 0 < link["received"] <= emulator["sent"], (emulator, link)


@realtime()
def test_closed_loop_walk_over_udp_against_the_emulator():
    r = run_udp_bench(duration_s=4.0, speed_mps=0.8, watchdog_s=BUSY_MACHINE_WATCHDOG_S)
    assert r["error"] is None and r["falls"] == 0
    assert r["mean_speed_mps"] == pytest.approx(0.8, rel=0.15)
    _assert_clean_link(r, walk_s=4.0)


@realtime()
def test_walks_with_5pct_loss_and_2ms_latency():
    r = run_udp_bench(
        duration_s=4.0,
        speed_mps=0.5,
        faults=Faults(latency_s=0.002, drop=0.05),
        watchdog_s=BUSY_MACHINE_WATCHDOG_S,
    )
    assert r["error"] is None and r["falls"] == 0
    assert r["mean_speed_mps"] == pytest.approx(0.5, rel=0.2)
    _assert_clean_link(r, walk_s=4.0)


@realtime()
def test_watchdog_damps_when_the_robot_goes_silent():
    port = _free_port()
    emu = _emulator(port, duration=1.5)
    robot = A1UdpRobot((LOOPBACK, port), local_port=0)
    try:
        robot.read_state()
        with pytest.raises(RobotLinkError, match="watchdog") as err:
            for _ in range(4000):
                robot.apply(MotorCommand.damping())
        # never before the watchdog's 50 ms (how soon after is a real-time figure: bench udp)
        silent_ms = float(str(err.value).split("for ")[1].split(" ms")[0])
        assert silent_ms >= 50, err.value
        assert robot.stats.received > 0 and robot.stats.stale == 0
    finally:
        robot.close()
        emu.wait(5)
    with pytest.raises(RobotLinkError, match="damping"):
        robot.apply(MotorCommand.damping())


def _fake_robot():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((LOOPBACK, 0))
    return sock


def _state(t: float) -> bytes:
    return encode_state(RobotState(t_s=t, foot_force_n=np.full(4, 30.0)))


def test_client_rejects_fuzz_and_foreign_sources_and_keeps_valid_states():
    robot_sock, stranger = _fake_robot(), _fake_robot()
    client = A1UdpRobot(robot_sock.getsockname(), local_port=0, safety=ClientSafety(watchdog_s=5.0))
    target = client.local_address
    rng = np.random.default_rng(0)
    good = _state(0.5)
    sent = 0
    for k in range(10_000):
        kind = k % 4
        if kind == 0:
            data = rng.integers(0, 256, int(rng.integers(0, 1500)), dtype=np.uint8).tobytes()
        elif kind == 1:
            data = good[: int(rng.integers(0, len(good)))]
        elif kind == 2:
            data = good + bytes(int(rng.integers(1, 64)))
        else:
            flipped = bytearray(good)
            flipped[int(rng.integers(len(flipped)))] ^= 1 << int(rng.integers(8))
            data = bytes(flipped)
        robot_sock.sendto(data, target)
        sent += 1
        if k % 20 == 0:  # drain as a control loop would; the kernel drops what overflows its buffer
            client._receive(until=time.monotonic() + 0.0005)
    stranger.sendto(_state(1.0), target)  # valid bytes, wrong source
    robot_sock.sendto(_state(2.0), target)
    client._receive(until=time.monotonic() + 0.2)
    s = client.stats
    # (almost) every packet seen; flips in the 3 bytes between the CRC-covered words and the
    # CRC (764–766, not covered by the A1's CRC) pass as valid, stale copies of t = 0.5 s
    assert s.rejected_decode + s.stale + s.received >= 0.99 * sent, s
    assert s.rejected_decode >= 0.98 * sent
    assert s.rejected_source == 1
    assert client.read_state().t_s == pytest.approx(2.0)
    client._sock.close()
    robot_sock.close()
    stranger.close()


def test_emulator_rejects_fuzz_and_keeps_the_last_valid_command():
    emu = A1Emulator(_free_port())
    sender = _fake_robot()
    try:
        good = MotorCommand(q_des=np.full(12, 0.3), kp=np.full(12, 20.0), kd=np.ones(12))
        sender.sendto(encode_command(good), emu.address)
        time.sleep(0.01)
        emu._drain_commands()
        rng = np.random.default_rng(1)
        for _ in range(10_000):
            data = bytearray(encode_command(good))
            data[int(rng.integers(len(data)))] ^= 1 << int(rng.integers(8))
            sender.sendto(
                bytes(data[: int(rng.integers(1, 700))]) if rng.random() < 0.5 else bytes(data), emu.address
            )
            if rng.random() < 0.05:
                emu._drain_commands()
        time.sleep(0.02)
        emu._drain_commands()
        assert emu.rejected > 9_000 and emu.received >= 1
        np.testing.assert_allclose(emu.command.q_des, 0.3, atol=1e-6)
        decode_command(encode_command(emu.command))  # still a sane command
    finally:
        emu.close()
        sender.close()


def test_client_safety_stops_a_position_jump():
    robot_sock = _fake_robot()
    client = A1UdpRobot(robot_sock.getsockname(), local_port=0, safety=ClientSafety(watchdog_s=5.0))
    try:
        robot_sock.sendto(_state(0.1), client.local_address)
        client.read_state()
        jump = MotorCommand(q_des=np.full(12, 0.0), kp=np.full(12, 50.0))
        jump.q_des[2] = -2.5  # the fake state has q = 0
        with pytest.raises(RobotLinkError, match="position jump"):
            client.apply(jump)
        # damping went out before the error reached us
        data, _ = robot_sock.recvfrom(2048)
        while True:
            try:
                robot_sock.settimeout(0.05)
                data, _ = robot_sock.recvfrom(2048)
            except TimeoutError:
                break
        assert np.all(decode_command(data).mode[:12] == 0)
    finally:
        client._sock.close()
        robot_sock.close()


def _env_over_udp(env_id: str, frame: np.ndarray, **options):
    """An emulator on a free loopback port, and ``env_id`` over it: the robot from its URL, as a
    user writes it, with the busy-machine watchdog (see above), and a camera showing ``frame``."""
    import gymnasium as gym

    import semloco  # noqa: F401  (registers the ids)
    from semloco.sensors.real_camera import FrameSourceCamera

    port = _free_port()
    emu = _emulator(port)
    safety = ClientSafety(watchdog_s=BUSY_MACHINE_WATCHDOG_S)
    robot = A1UdpRobot.from_url(f"udp://{LOOPBACK}:{port}", safety=safety)
    height, width = frame.shape[:2]
    camera = FrameSourceCamera(lambda: frame, width, height)
    return emu, gym.make(env_id, robot=robot, image_size=(width, height), camera=camera, **options)


@realtime()
def test_same_env_api_over_udp_with_a_fake_camera():
    frame = np.full((48, 64, 3), 77, np.uint8)
    emu, env = _env_over_udp("semloco/A1Terrain-v0", frame)
    try:
        obs, info = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        for _ in range(3):
            obs, _, terminated, _, info = env.step(np.array([0.6, 0.0], np.float32))
        assert not terminated and info["failure"] is None
        np.testing.assert_array_equal(obs["image"], frame)
        assert info["terrain"] is None and info["max_safe_speed_mps"] is None  # a robot cannot know
        assert info["distance_m"] > 0.1
        link = info["link"]
        assert link["received"] > 0 and link["stale"] == 0 and link["rejected_decode"] == 0, link
    finally:
        env.close()
        emu.terminate()
        emu.wait(5)


@realtime()
def test_the_field_task_over_udp_reaches_its_goal_by_odometry():
    """The field env's API over the link: the goal observation from the odometry, a field
    policy's actions unchanged, and the goal judged by the odometry."""
    from semloco.policies.navigation import StraightToGoal
    from semloco.terrain.field import field_from_mapping

    near = field_from_mapping(
        "near",
        {"size_m": [8.0, 8.0], "cell_m": 2.0, "default": "asphalt", "start": [2.0, 4.0], "goal": [3.5, 5.0]}
        | {"goal_radius_m": 0.75},
    )
    emu, env = _env_over_udp(
        "semloco/A1Field-v0", np.full((48, 64, 3), 77, np.uint8), field=near, action_mode="skill"
    )
    policy = StraightToGoal("straight", speed_fn=lambda image: 0.6)
    try:
        obs, info = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        # told it stands at the start facing +x: the goal 1.5 m ahead and 1 m to the left
        np.testing.assert_allclose(obs["goal"], [1.5, 1.0], atol=0.02)
        assert (info["x_m"], info["y_m"]) == (2.0, 4.0) and info["goal_reached"] is False
        distances = [info["distance_to_goal_m"]]
        for _ in range(40):
            obs, _, terminated, truncated, info = env.step(policy(obs, info))
            distances.append(info["distance_to_goal_m"])
            if terminated or truncated:
                break
        assert terminated and info["goal_reached"] and info["failures"] == 0, info
        assert distances[-1] <= 0.75 < distances[0]
        assert info["odom_y_m"] > 4.0  # it turned left towards the goal
        assert info["terrain"] is None and info["max_safe_speed_mps"] is None  # a robot cannot know
        assert info["energy_j"] > 0 and info["path_length_m"] > 0.5
    finally:
        env.close()
        emu.terminate()
        emu.wait(5)


def test_the_field_task_over_udp_refuses_what_only_the_simulator_does():
    from semloco.envs import make_field_env

    url = f"udp://{LOOPBACK}:9"
    with pytest.raises(ValueError, match="max_failures must be 0"):
        make_field_env(robot=url, max_failures=3)
    with pytest.raises(ValueError, match="steered by skills"):
        make_field_env(robot=url, action_mode="motor")
    with pytest.raises(ValueError, match="need the simulator"):
        make_field_env(robot=url, terrain_seed=3)
    with pytest.raises(ValueError, match="unknown field 'atlantis'"):
        make_field_env(robot=url, field="atlantis")
    with pytest.raises(ValueError, match="camera= is for robot="):
        make_field_env(camera=object())


def test_robot_env_refuses_simulator_only_options():
    from semloco.envs import make_terrain_env

    with pytest.raises(ValueError, match="need the simulator"):
        make_terrain_env(robot=f"udp://{LOOPBACK}:9", terrain_seed=3)
    with pytest.raises(ValueError, match="camera= is for robot="):
        make_terrain_env(camera=object())


def test_robot_env_refuses_simulator_settings_given_in_a_config_and_unknown_options():
    from semloco.envs import EnvConfig, make_terrain_env

    with pytest.raises(ValueError, match=r"\['segmentation', 'terrain_seed'\] need the simulator"):
        make_terrain_env(robot=f"udp://{LOOPBACK}:9", config=EnvConfig(terrain_seed=3), segmentation=True)
    with pytest.raises(TypeError, match=r"unknown env option.*teleport; accepted: robot, camera"):
        make_terrain_env(robot=f"udp://{LOOPBACK}:9", teleport=True)


@realtime()
def test_udp_bench_reports_the_link_figures(capsys):
    from semloco.cli import main

    capsys.readouterr()  # a retried attempt (`realtime`) reads its own output, not the one before
    assert main(["bench", "udp", "--duration", "1", "--watchdog-ms", "500", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert set(r) >= {"link", "emulator", "tick_ms_median", "mean_speed_mps", "falls", "error", "machine"}
    assert set(r["link"]) >= {"loop_hz", "period_jitter_ms_p99", "late_periods", "states_per_command"}
    assert r["faults"]["drop"] == 0.0 and r["duration_s"] == 1.0
    assert "states per command" in format_udp(r)
