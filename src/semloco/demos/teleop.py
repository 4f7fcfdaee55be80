"""Teleoperation: a person picks the forward speed and yaw rate while the controller walks.

`TeleopCommand` is the joystick-like state, changed by key or gamepad events (tested without
a display). `KeyboardTeleop` drives it from the MuJoCo viewer's keyboard (arrow keys: speed
±0.1 m/s and yaw ±0.1 rad/s; space: back to the slowest speed and no turn; Q or Esc: stop
recording), with the keys and the current command written over the view and the camera
following the robot. `GamepadTeleop` (``pip install semloco[teleop]``) reads the left stick through pygame.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass

import numpy as np

from semloco.control.gait import SPEED_CLIP_MPS
from semloco.robot.a1 import TRUNK_BODY
from semloco.sensors.camera import select_gl_backend

# GLFW key codes, as the MuJoCo viewer's key_callback reports them
KEY_UP, KEY_DOWN, KEY_LEFT, KEY_RIGHT, KEY_SPACE, KEY_Q, KEY_ESCAPE = 265, 264, 263, 262, 32, 81, 256

KEYBOARD_HELP = (
    ("Up / Down", "speed +/- 0.1 m/s"),
    ("Left / Right", "turn left / right 0.1 rad/s"),
    ("Space", "slowest speed, no turn"),
    ("Q / Esc", "stop recording"),
)
"""The keys `TeleopCommand.on_key` understands, as the viewer shows them (key, effect)."""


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

    def help_text(self, keys: tuple[tuple[str, str], ...] = KEYBOARD_HELP) -> tuple[str, str]:
        """The on-screen help: (left column, right column), one line per key, then the command."""
        names = [k for k, _ in keys] + ["speed", "yaw rate"]
        effects = [e for _, e in keys] + [f"{self.speed_mps:.2f} m/s", f"{self.yaw_rate_rps:+.2f} rad/s"]
        return "\n".join(names), "\n".join(effects)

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


def use_display() -> str | None:
    """Check for a display and, before MuJoCo is imported, move the camera's rendering off GLFW,
    which the viewer will own (`select_gl_backend`); returns ``MUJOCO_GL``."""
    require_display()
    return select_gl_backend(beside_viewer=True)


class KeyboardTeleop:
    """Keyboard teleoperation in the MuJoCo viewer of the trail env (needs a display).

    The viewer's side panels are hidden (Tab / Shift+Tab show them) so that the view holds the
    robot, which the camera follows, and the help: `KEYBOARD_HELP` and the current command.
    """

    help_keys = KEYBOARD_HELP

    def __init__(self, env, command: TeleopCommand | None = None):
        require_display()
        import mujoco
        import mujoco.viewer

        self.command = command or TeleopCommand()
        base = env.unwrapped
        model = base.world.model
        running = set(threading.enumerate())
        self._viewer = mujoco.viewer.launch_passive(
            model, base.robot.data, key_callback=self.command.on_key, show_left_ui=False, show_right_ui=False
        )
        # the viewer's thread, to wait for in close(): one still drawing when the env frees the
        # model, or when GLFW terminates at exit, crashes the process
        self._viewer_threads = set(threading.enumerate()) - running
        with self._viewer.lock():
            cam = self._viewer.cam
            cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            cam.trackbodyid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, TRUNK_BODY)
            # behind and above the robot, looking along the trail (+x)
            cam.distance, cam.azimuth, cam.elevation = 2.0, 0.0, -20.0
        self._font = mujoco.mjtFontScale.mjFONTSCALE_150
        self._corner = mujoco.mjtGridPos.mjGRID_TOPLEFT

    def __call__(self, x_m: float, y_m: float, heading_rad: float) -> tuple[float, float]:
        self._viewer.set_texts((self._font, self._corner, *self.command.help_text(self.help_keys)))
        self._viewer.sync()
        if not self._viewer.is_running():
            self.command.done = True
        return self.command.speed_mps, self.command.yaw_rate_rps

    @property
    def done(self) -> bool:
        return self.command.done

    def close(self, timeout_s: float = 10.0) -> None:
        """Close the viewer and wait (at most ``timeout_s``) until its thread has ended."""
        self._viewer.close()
        for thread in self._viewer_threads:
            thread.join(timeout_s)


GAMEPAD_HELP = (
    ("left stick", "speed (up: faster), turn"),
    ("button 0", "stop recording"),
    ("Q / Esc", "stop recording"),
)
"""The gamepad controls, as the viewer shows them (control, effect)."""


class GamepadTeleop(KeyboardTeleop):
    """Gamepad teleoperation (left stick; button 0 ends), through pygame, plus the viewer.

    The gamepad is looked for before the viewer opens: without one, nothing is left running.
    """

    help_keys = GAMEPAD_HELP

    def __init__(self, env, command: TeleopCommand | None = None):
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")  # stdout carries teleop's JSON
        try:
            import pygame
        except ImportError as err:
            raise TeleopUnavailableError(
                "gamepad teleop needs pygame: pip install 'semloco[teleop]'"
            ) from err
        pygame.init()
        pygame.joystick.init()
        if pygame.joystick.get_count() == 0:
            pygame.quit()
            raise TeleopUnavailableError("no gamepad found (pygame sees 0 joysticks)")
        self._pygame, self._pad = pygame, pygame.joystick.Joystick(0)
        super().__init__(env, command)

    def __call__(self, x_m: float, y_m: float, heading_rad: float) -> tuple[float, float]:
        self._pygame.event.pump()
        self.command.on_stick(-self._pad.get_axis(1), self._pad.get_axis(0))
        if self._pad.get_button(0):
            self.command.done = True
        return super().__call__(x_m, y_m, heading_rad)
