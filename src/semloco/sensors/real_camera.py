"""Cameras for the real robot: an OpenCV device (a RealSense's RGB stream appears as one) and
a frame-source adapter (for tests, recorded video, or any other driver)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from semloco.sensors.camera import CameraFrame


class FrameSourceCamera:
    """A `Camera` over any callable returning (H, W, 3) uint8 RGB frames."""

    def __init__(self, source: Callable[[], np.ndarray], width: int = 424, height: int = 240):
        self.source, self.width, self.height = source, width, height

    def read(self, labels: bool = False, depth: bool = False) -> CameraFrame:
        if labels or depth:
            raise ValueError("a real camera gives RGB only (no labels / depth)")
        frame = np.asarray(self.source())
        if frame.shape != (self.height, self.width, 3) or frame.dtype != np.uint8:
            raise ValueError(
                f"frame source gave {frame.dtype} {frame.shape}, expected uint8 "
                f"({self.height}, {self.width}, 3)"
            )
        return CameraFrame(rgb=frame)

    def close(self) -> None:
        pass


class OpenCvCamera(FrameSourceCamera):
    """A V4L2 / OpenCV camera (e.g. the A1's RealSense D435i RGB stream), resized to the
    policy's image size. Needs the optional extra: ``pip install semloco[camera]``."""

    def __init__(self, device: int | str = 0, width: int = 424, height: int = 240):
        try:
            import cv2
        except ImportError as err:
            raise ImportError("OpenCvCamera needs OpenCV: pip install 'semloco[camera]'") from err
        self._cv2 = cv2
        self._cap = cv2.VideoCapture(device)
        if not self._cap.isOpened():
            raise RuntimeError(f"cannot open camera device {device!r}")
        super().__init__(self._grab, width, height)

    def _grab(self) -> np.ndarray:
        ok, bgr = self._cap.read()
        if not ok:
            raise RuntimeError("camera returned no frame")
        bgr = self._cv2.resize(bgr, (self.width, self.height), interpolation=self._cv2.INTER_AREA)
        return bgr[..., ::-1].copy()

    def close(self) -> None:
        self._cap.release()
