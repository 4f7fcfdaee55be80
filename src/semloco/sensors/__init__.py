"""Cameras: the `Camera` protocol and the simulated A1 front camera."""

from semloco.sensors.camera import Camera, CameraFrame, MujocoCamera, RenderBackendError, select_gl_backend

__all__ = ["Camera", "CameraFrame", "MujocoCamera", "RenderBackendError", "select_gl_backend"]
