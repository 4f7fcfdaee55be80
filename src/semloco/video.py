"""MP4 writing through the ffmpeg binary that ``imageio-ffmpeg`` ships (``pip install 'semloco[video]'``)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np


class VideoUnavailableError(ValueError):
    """No ffmpeg to encode with."""


def ffmpeg_exe() -> str:
    try:
        import imageio_ffmpeg
    except ImportError as err:
        raise VideoUnavailableError("MP4 output needs imageio-ffmpeg: pip install 'semloco[video]'") from err
    return imageio_ffmpeg.get_ffmpeg_exe()


class Mp4Writer:
    """Write RGB frames (H, W, 3) uint8 of one size to an H.264 MP4 at ``fps``.

    Use as a context manager; ``write(frame)`` per frame. Odd sizes are padded by one pixel
    (H.264 with yuv420p needs even sizes).
    """

    def __init__(self, path: Path | str, fps: float = 3.0):
        self.path, self.fps = Path(path), float(fps)
        self._exe = ffmpeg_exe()
        self._proc: subprocess.Popen | None = None
        self._shape: tuple[int, int] | None = None
        self.frames = 0

    def _start(self, h: int, w: int) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        cmd = [
            self._exe,
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-s",
            f"{w}x{h}",
            "-r",
            f"{self.fps}",
            "-i",
            "-",
            "-c:v",
            "libx264",
            "-pix_fmt",
            "yuv420p",
            "-crf",
            "23",
            str(self.path),
        ]
        self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE)
        self._shape = (h, w)

    def write(self, frame: np.ndarray) -> None:
        f = np.asarray(frame, np.uint8)
        f = np.pad(f, ((0, f.shape[0] % 2), (0, f.shape[1] % 2), (0, 0)), mode="edge")
        if self._proc is None:
            self._start(*f.shape[:2])
        if f.shape[:2] != self._shape:
            raise ValueError(f"frame {f.shape[:2]} differs from the video's {self._shape}")
        self._proc.stdin.write(np.ascontiguousarray(f).tobytes())
        self.frames += 1

    def close(self) -> None:
        if self._proc is not None:
            self._proc.stdin.close()
            if self._proc.wait() != 0:
                raise RuntimeError(f"ffmpeg failed writing {self.path}")
            self._proc = None

    def __enter__(self) -> Mp4Writer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
