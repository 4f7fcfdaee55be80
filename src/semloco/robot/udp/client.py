"""`A1UdpRobot`: the real A1 (or the emulator) behind the `Robot` protocol, over UDP.

Each `apply` sends one command packet and then waits out the rest of the control period while
receiving state packets; `read_state` returns the newest valid one. Packets that fail to decode
(length, CRC, level flag, non-finite values) or come from any address other than the robot's
are dropped and counted. A client-side safety layer, independent of the robot's own, runs
before anything is sent (see `ClientSafety`).
"""

from __future__ import annotations

import math
import select
import socket
import time
from dataclasses import dataclass, field
from urllib.parse import parse_qs, urlparse

import numpy as np

from semloco.robot import a1
from semloco.robot.safety import SafetyLimits, clamp_command
from semloco.robot.types import MotorCommand, RobotState
from semloco.robot.udp.wire import MODE_DAMPING, MODE_SERVO, Header, WireError, decode_state, encode_command

A1_ADDRESS = ("192.168.123.10", 8007)
"""The A1 motor controller's documented address (never used by tests: they use loopback)."""
A1_CLIENT_PORT = 8080


class RobotLinkError(RuntimeError):
    """The robot stopped answering, tipped over, or the safety layer stopped it; motors are
    in damping when this is raised."""


@dataclass(frozen=True)
class ClientSafety:
    """The client's own safety limits.

    Attributes
    ----------
    limits : joint and torque limits (q_des is clamped except for joints with kp = 0 or PosStopF).
    power_limit_w : budget on Σ|τ·q̇| estimated from the last state; ``power_strikes`` violations
        in a row switch to damping.
    max_jump_rad : largest allowed |q_des − q| on a joint with a position loop.
    watchdog_s : no valid state for this long → damping and `RobotLinkError`.
    max_tilt_rad : trunk tilt (from the IMU) beyond which the robot counts as tipped over.
    """

    limits: SafetyLimits = field(default_factory=SafetyLimits)
    power_limit_w: float = 1500.0
    power_strikes: int = 10
    max_jump_rad: float = 1.2
    watchdog_s: float = 0.05
    max_tilt_rad: float = 1.2


@dataclass
class LinkStats:
    """Counters of the UDP link."""

    sent: int = 0
    received: int = 0
    rejected_decode: int = 0
    rejected_source: int = 0
    stale: int = 0  # valid, but older than a state already seen (reordered or duplicated)
    late_periods: int = 0  # control periods that overran their deadline
    period_s: list = field(default_factory=list, repr=False)

    def summary(self) -> dict:
        """Counters, plus the loop rate and the period jitter (p99 of |period − mean period|)
        over the periods recorded since ``period_s`` was last cleared."""
        periods = np.diff(self.period_s) if len(self.period_s) > 2 else np.array([np.nan])
        mean = float(np.mean(periods))
        ok = mean > 0
        return {
            "sent": self.sent,
            "received": self.received,
            "rejected_decode": self.rejected_decode,
            "rejected_source": self.rejected_source,
            "stale": self.stale,
            "late_periods": self.late_periods,
            "states_per_command": self.received / max(self.sent, 1),
            "loop_hz": 1.0 / mean if ok else None,
            "period_jitter_ms_p99": float(np.percentile(np.abs(periods - mean), 99) * 1e3) if ok else None,
        }


def parse_robot_url(url: str) -> tuple[tuple[str, int], int]:
    """``udp://HOST:PORT[?local_port=N]`` → ((host, port), local port)."""
    u = urlparse(url)
    if u.scheme != "udp" or not u.hostname or not u.port:
        raise ValueError(f"robot URL must look like udp://HOST:PORT, got {url!r}")
    query = parse_qs(u.query)
    local = int(query.get("local_port", ["0"])[0])
    return (socket.gethostbyname(u.hostname), u.port), local


class A1UdpRobot:
    """The A1 over its low-level UDP protocol, implementing `semloco.robot.Robot`.

    Parameters
    ----------
    robot_address : (host, port) of the robot's motor controller (A1: 192.168.123.10:8007).
    local_port : port to bind (the A1 sends to 8080; 0 picks a free one, fine for the emulator).
    control_dt_s : control period (2–2.5 ms; default `a1.CONTROL_DT_S`).
    safety : the client-side safety layer.
    """

    def __init__(
        self,
        robot_address: tuple[str, int] = A1_ADDRESS,
        local_port: int = A1_CLIENT_PORT,
        control_dt_s: float = a1.CONTROL_DT_S,
        safety: ClientSafety | None = None,
        bind_host: str = "0.0.0.0",
    ):
        if not 0.001 <= control_dt_s <= 0.01:
            raise ValueError(f"control_dt_s={control_dt_s} outside 1 to 10 ms")
        self.robot_address = (socket.gethostbyname(robot_address[0]), int(robot_address[1]))
        self.control_dt_s = control_dt_s
        self.safety = safety or ClientSafety()
        self.stats = LinkStats()
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)  # bursts must not be lost
        self._sock.bind((bind_host, local_port))
        self._sock.setblocking(False)
        self.local_address = self._sock.getsockname()
        self._state: RobotState | None = None
        self._last_rx = time.monotonic()
        self._last_tick = -1
        self._deadline = None
        self._power_strikes = 0
        self._sn = 0
        self._damped = False

    @classmethod
    def from_url(cls, url: str, **kwargs) -> A1UdpRobot:
        address, local = parse_robot_url(url)
        return cls(address, local_port=local, **kwargs)

    # --- Robot protocol ---------------------------------------------------------------------------
    def read_state(self) -> RobotState:
        """The newest valid state (waits up to the watchdog time for the first one)."""
        if self._state is None:
            # the motor controller answers commands: send damping until the first state arrives
            give_up = time.monotonic() + self.safety.watchdog_s * 20
            while self._state is None and time.monotonic() < give_up:
                self._send(MotorCommand.damping(), modes=np.full(a1.NUM_JOINTS, MODE_DAMPING))
                self._receive(until=time.monotonic() + self.control_dt_s)
            self._last_rx = time.monotonic()
            if self._state is None:
                self._fail(
                    f"no state from the robot at {self.robot_address[0]}:{self.robot_address[1]} "
                    f"within {self.safety.watchdog_s * 20:.2f} s"
                )
        self._watchdog()
        return self._state

    def apply(self, cmd: MotorCommand) -> None:
        """Check ``cmd`` through the safety layer, send it, then receive until the period ends."""
        if self._damped:
            raise RobotLinkError("robot link is in damping after an earlier error; reconnect")
        self._send(self._make_safe(cmd))
        now = time.monotonic()
        self._deadline = (self._deadline or now) + self.control_dt_s
        if now > self._deadline:  # overran: do not try to catch up with a burst
            self.stats.late_periods += 1
            self._deadline = now
        self._receive(until=self._deadline)
        self.stats.period_s.append(time.monotonic())
        self._watchdog()

    # --- lifecycle ------------------------------------------------------------------------------------
    def damp(self, repeats: int = 5) -> None:
        """Send damping to every motor (repeated, against packet loss)."""
        for _ in range(repeats):
            self._send(MotorCommand.damping(), modes=np.full(a1.NUM_JOINTS, MODE_DAMPING))
            time.sleep(self.control_dt_s)

    def close(self) -> None:
        """End in damping, never with a last stale torque; then release the socket."""
        if self._sock.fileno() >= 0:
            try:
                self.damp()
            finally:
                self._sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # --- internals ------------------------------------------------------------------------------------
    def _make_safe(self, cmd: MotorCommand) -> MotorCommand:
        cfg = self.safety
        safe = clamp_command(cmd, cfg.limits)
        if self._state is not None:
            loop = safe.kp > 0
            jump = np.abs(safe.q_des - self._state.q)
            if (jump[loop] > cfg.max_jump_rad).any():
                self._fail(f"position jump {jump[loop].max():.2f} rad exceeds {cfg.max_jump_rad} rad")
            power = float(np.abs(self._state.tau_est * self._state.dq).sum())
            self._power_strikes = self._power_strikes + 1 if power > cfg.power_limit_w else 0
            if self._power_strikes >= cfg.power_strikes:
                self._fail(
                    f"power {power:.0f} W above {cfg.power_limit_w:.0f} W for {cfg.power_strikes} periods"
                )
        return safe

    def _send(self, cmd: MotorCommand, modes=None) -> None:
        self._sn = (self._sn + 1) & 0xFFFFFFFF
        packet = encode_command(
            cmd, Header(sn=self._sn), modes=modes if modes is not None else np.full(a1.NUM_JOINTS, MODE_SERVO)
        )
        try:
            self._sock.sendto(packet, self.robot_address)
            self.stats.sent += 1
        except OSError:  # a full buffer or an unreachable host: the watchdog will notice
            pass

    def _receive(self, until: float) -> None:
        while True:
            timeout = until - time.monotonic()
            readable, _, _ = select.select([self._sock], [], [], max(timeout, 0.0))
            if not readable:
                if timeout <= 0:
                    return
                continue
            while True:
                try:
                    data, source = self._sock.recvfrom(2048)
                except BlockingIOError:
                    break
                except OSError:
                    return
                self._accept(data, source)

    def _accept(self, data: bytes, source) -> None:
        if (source[0], source[1]) != self.robot_address:
            self.stats.rejected_source += 1
            return
        try:
            packet = decode_state(data)
        except WireError:
            self.stats.rejected_decode += 1
            return
        if packet.tick_us <= self._last_tick:
            self.stats.stale += 1
            return
        self._last_tick = packet.tick_us
        self.stats.received += 1
        self._state = packet.to_robot_state()
        self._last_rx = time.monotonic()

    def _watchdog(self) -> None:
        silent = time.monotonic() - self._last_rx
        if silent > self.safety.watchdog_s:
            limit_ms = 1e3 * self.safety.watchdog_s
            self._fail(f"no state from the robot for {1e3 * silent:.0f} ms (watchdog {limit_ms:.0f} ms)")
        _, x, y, _ = self._state.quat_wxyz / np.linalg.norm(self._state.quat_wxyz)
        tilt = math.acos(min(max(1.0 - 2.0 * (x * x + y * y), -1.0), 1.0))
        if tilt > self.safety.max_tilt_rad:
            self._fail(f"robot tipped over (tilt {math.degrees(tilt):.0f}°)")

    def _fail(self, reason: str) -> None:
        self._damped = True
        if self._sock.fileno() >= 0:
            self.damp()
        raise RobotLinkError(f"{reason}; all motors switched to damping")
