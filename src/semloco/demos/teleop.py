"""Teleoperation: a person picks the forward speed and yaw rate while the controller walks.

`TeleopCommand` is the joystick-like state, changed by key or gamepad events (tested without
a display). `KeyboardTeleop` drives it from the MuJoCo viewer's keyboard (arrow keys: speed
±0.1 m/s and yaw ±0.1 rad/s; space: back to the slowest speed and no turn; Q or Esc: stop
recording). `GamepadTeleop` (``pip install semloco[teleop]``) reads the left stick through pygame.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from semloco.control.gait import SPEED_CLIP_MPS

# GLFW key codes, as the MuJoCo viewer's key_callback reports them
KEY_UP, KEY_DOWN, KEY_LEFT, KEY_RIGHT, KEY_SPACE, KEY_Q, KEY_ESCAPE = 265, 264, 263, 262, 32, 81, 256


@dataclass
class TeleopCommand:
    """The operator's current command (what a joystick holds)."""

    speed_mps: float = 0.8
    yaw_rate_rps: float = 0.0
    speed_step_mps: float = 0.1
    yaw_step_rps: float = 0.1
    max_yaw_rate_rps: float = 1.0
    done: bool = False

    def on_key(self, key: int) -> None:
        """Apply one key press (GLFW code)."""
        if key == KEY_UP:
            self.speed_mps += self.speed_step_mps
        elif key == KEY_DOWN:
            self.speed_mps -= self.speed_step_mps
        elif key == KEY_LEFT:
            self.yaw_rate_rps += self.yaw_step_rps
        elif key == KEY_RIGHT:
            self.yaw_rate_rps -= self.yaw_step_rps
        elif key == KEY_SPACE:
            self.speed_mps, self.yaw_rate_rps = SPEED_CLIP_MPS[0], 0.0
        elif key in (KEY_Q, KEY_ESCAPE):
            self.done = True
        self.speed_mps = round(float(np.clip(self.speed_mps, *SPEED_CLIP_MPS)), 6)
        self.yaw_rate_rps = round(
            float(np.clip(self.yaw_rate_rps, -self.max_yaw_rate_rps, self.max_yaw_rate_rps)), 6
        )

    def on_stick(self, forward: float, turn: float) -> None:
        """Set from stick axes in [−1, 1] (forward up, turn right positive)."""
        lo, hi = SPEED_CLIP_MPS
        self.speed_mps = float(lo + (hi - lo) * (np.clip(forward, -1, 1) + 1) / 2)
        self.yaw_rate_rps = float(-np.clip(turn, -1, 1) * self.max_yaw_rate_rps)


class TeleopUnavailableError(ValueError):
    """Teleoperation cannot start here (no display, no pygame, no gamepad)."""


def require_display() -> None:
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise TeleopUnavailableError(
            "teleop needs a display (DISPLAY is not set); record with --demonstrator scripted "
            "on a headless machine"
        )


class KeyboardTeleop:
    """Keyboard teleoperation in the MuJoCo viewer of an `A1TerrainEnv` (needs a display)."""

    def __init__(self, env, command: TeleopCommand | None = None):
        require_display()
        import mujoco.viewer

        self.command = command or TeleopCommand()
        base = env.unwrapped
        self._viewer = mujoco.viewer.launch_passive(
            base.world.model, base.robot.data, key_callback=self.command.on_key
        )

    def __call__(self, x_m: float, y_m: float, heading_rad: float) -> tuple[float, float]:
        self._viewer.sync()
        if not self._viewer.is_running():
            self.command.done = True
        return self.command.speed_mps, self.command.yaw_rate_rps

    @property
    def done(self) -> bool:
        return self.command.done

    def close(self) -> None:
        self._viewer.close()


class GamepadTeleop(KeyboardTeleop):
    """Gamepad teleoperation (left stick; button 0 ends), through pygame, plus the viewer."""

    def __init__(self, env, command: TeleopCommand | None = None):
        try:
            import pygame
        except ImportError as err:
            raise TeleopUnavailableError(
                "gamepad teleop needs pygame: pip install 'semloco[teleop]'"
            ) from err
        super().__init__(env, command)
        pygame.init()
        pygame.joystick.init()
        if pygame.joystick.get_count() == 0:
            raise TeleopUnavailableError("no gamepad found (pygame sees 0 joysticks)")
        self._pygame, self._pad = pygame, pygame.joystick.Joystick(0)

    def __call__(self, x_m: float, y_m: float, heading_rad: float) -> tuple[float, float]:
        self._pygame.event.pump()
        self.command.on_stick(-self._pad.get_axis(1), self._pad.get_axis(0))
        if self._pad.get_button(0):
            self.command.done = True
        return super().__call__(x_m, y_m, heading_rad)
