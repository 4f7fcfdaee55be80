"""A MuJoCo-backed A1 motor controller on UDP: what the real robot does, for loopback tests.

It receives command packets, applies the newest valid one with the same `MujocoRobot` the
simulation uses, steps physics in real time and sends a state packet every period to whoever
sent the last valid command. Faults can be injected on the state stream: latency, loss,
duplication, reordering and corruption. It composes a scene or a terrain world with the robot,
so it lives with the simulations.

The state packet's IMU Euler angles (``rpy``) are the roll, pitch and yaw of the packet's own
quaternion (Z-Y-X: R = Rz(yaw)·Ry(pitch)·Rx(roll), as the SDK's ``IMU.rpy``), so a client
reading tilt from either sees the same. Joint accelerations (``ddq``) stay 0: the compressed
packet holds them as int16 with no documented scale (shared/design/A1_ROBOT.md), and no client
of this project reads them.
"""

from __future__ import annotations

import heapq
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from semloco.control.geometry import matrix_to_rpy, quat_to_matrix
from semloco.robot import MotorCommand, MujocoRobot, MujocoRobotConfig, a1
from semloco.robot.profiles import DEFAULT_PROFILE
from semloco.robot.udp.wire import WireError, decode_command, encode_state
from semloco.sim.scene import WalkSceneSpec, build_walk_scene
from semloco.sim.world_robot import robot_on_world
from semloco.terrain import load_catalogue, load_trail
from semloco.terrain.layouts import TrailLayout
from semloco.terrain.world import TiledWorld


@dataclass(frozen=True)
class Faults:
    """Faults injected on outgoing state packets (probabilities per packet)."""

    latency_s: float = 0.0
    drop: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    corrupt: float = 0.0

    def __post_init__(self):
        for name in ("drop", "duplicate", "reorder", "corrupt"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"fault probability {name}={p} outside [0, 1]")
        if not 0.0 <= self.latency_s <= 1.0:
            raise ValueError(f"latency_s={self.latency_s} outside [0, 1] s")


class A1Emulator:
    """Serve a simulated A1 on ``host:port`` (loopback by default), on flat ground (or
    ``scene``) or on a semantic-terrain ``trail``; ``profile`` is the simulated A1
    (`semloco.robot.profiles`, the realistic ``"a1"`` by default)."""

    def __init__(
        self,
        port: int,
        host: str = "127.0.0.1",
        scene: WalkSceneSpec | None = None,
        faults: Faults | None = None,
        seed: int = 0,
        control_dt_s: float = a1.CONTROL_DT_S,
        trail: str | None = None,
        profile: str = DEFAULT_PROFILE,
    ):
        config = MujocoRobotConfig(control_dt_s=control_dt_s, profile=profile)
        self.world = None
        if trail is None:
            self.robot = MujocoRobot(build_walk_scene(scene or WalkSceneSpec()), config)
            self.robot.reset(base_pos_m=(0.0, 0.0, 0.32))
        else:  # the robot on a semantic-terrain trail, with the terrain's feel
            catalogue = load_catalogue()
            # it never renders: no textures (most of the build)
            self.world = TiledWorld(
                TrailLayout(load_trail(trail, catalogue), catalogue, seed), textures=False
            )
            self.robot, _ = robot_on_world(self.world, config)
            x = self.world.layout.start_xy_m[0]
            z = float(self.world.ground_height(np.array([x]), np.zeros(1))[0])
            self.robot.reset(base_pos_m=(x, 0.0, z + 0.32))
        self.faults = faults or Faults()
        self.rng = np.random.default_rng(seed)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, port))
        self.sock.setblocking(False)
        self.address = self.sock.getsockname()
        self.command = MotorCommand.damping()
        self.client = None
        self.received = 0
        self.rejected = 0
        self.sent = 0
        self._queue: list[tuple[float, int, bytes]] = []
        self._k = 0

    def _drain_commands(self) -> None:
        while True:
            try:
                data, source = self.sock.recvfrom(2048)
            except (BlockingIOError, OSError):
                return
            try:
                self.command = decode_command(data).to_motor_command()
            except WireError:
                self.rejected += 1
                continue
            self.received += 1
            self.client = source

    def _emit(self, packet: bytes, now: float) -> None:
        f = self.faults
        if self.rng.random() < f.drop:
            return
        if self.rng.random() < f.corrupt:
            flipped = bytearray(packet)
            flipped[int(self.rng.integers(len(flipped)))] ^= 1 << int(self.rng.integers(8))
            packet = bytes(flipped)
        delay = f.latency_s + (
            self.rng.uniform(0, 2 * self.robot.control_dt_s) if self.rng.random() < f.reorder else 0.0
        )
        copies = 2 if self.rng.random() < f.duplicate else 1
        for _ in range(copies):
            self._k += 1
            heapq.heappush(self._queue, (now + delay, self._k, packet))

    def _flush(self, now: float) -> None:
        while self._queue and self._queue[0][0] <= now and self.client is not None:
            _, _, packet = heapq.heappop(self._queue)
            try:
                self.sock.sendto(packet, self.client)
                self.sent += 1
            except OSError:
                pass

    def state_packet(self) -> bytes:
        """The state packet of the robot now (what one tick sends, before faults)."""
        state = self.robot.read_state()
        return encode_state(state, rpy_rad=matrix_to_rpy(quat_to_matrix(state.quat_wxyz)))

    def serve(self, duration_s: float | None = None, stop: Callable[[], bool] | None = None) -> None:
        """Run in real time until ``duration_s`` has passed (forever when None) or, checked
        once a tick, ``stop()`` is true."""
        dt = self.robot.control_dt_s
        start = next_tick = time.monotonic()
        while duration_s is None or time.monotonic() - start < duration_s:
            self._drain_commands()  # first: what the client sent before it said stop is counted
            if stop is not None and stop():
                return
            self.robot.apply(self.command)
            if self.world is not None:
                self.world.update(float(self.robot.data.qpos[0]), float(self.robot.data.qpos[1]))
            now = time.monotonic()
            self._emit(self.state_packet(), now)
            self._flush(now)
            next_tick += dt
            sleep = next_tick - time.monotonic()
            if sleep > 0:
                time.sleep(sleep)
            else:
                next_tick = time.monotonic()  # fell behind: do not burst

    def close(self) -> None:
        self.sock.close()
