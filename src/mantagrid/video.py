"""MP4 video (H.264, yuv420p) from RGB frames, with imageio and imageio-ffmpeg.

Needs the ``viz`` extra (``pip install 'mantagrid[viz]'``). H.264 in yuv420p needs an even
width and height, so frames with an odd side are padded by repeating their last row or
column. The first frame fixes the video size; every later frame must have the same size.
Rendering the frames is done elsewhere.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mantagrid.errors import RunFolderError, require_extra

DEFAULT_FPS = 30


def pad_to_even(frame: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """``frame`` (H, W, C) padded by edge repetition to an even height and width."""
    pad_h = frame.shape[0] % 2
    pad_w = frame.shape[1] % 2
    if not (pad_h or pad_w):
        return frame
    return np.pad(frame, ((0, pad_h), (0, pad_w), (0, 0)), mode="edge")


class VideoWriter:
    """Writes an MP4 file frame by frame; a context manager.

    ``append(frame)`` takes an RGB ``uint8`` array (H, W, 3) (an alpha channel (H, W, 4) is
    dropped). The file is finished by :meth:`close` (also on leaving a ``with`` block, even
    because of an exception, so the frames written so far stay readable). If no frame was
    appended, no file is written.
    """

    def __init__(
        self, path: str | os.PathLike[str], fps: float = DEFAULT_FPS, *, quality: float = 8.0
    ) -> None:
        require_extra("imageio", "viz")
        require_extra("imageio_ffmpeg", "viz")
        if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 1000):
            raise RunFolderError(f"video fps must be in (0, 1000], got {fps!r}")
        if not (isinstance(quality, (int, float)) and 0 <= quality <= 10):
            raise RunFolderError(f"video quality must be in [0, 10], got {quality!r}")
        self.path = Path(path)
        self.fps = float(fps)
        self.quality = float(quality)
        self._writer: Any = None
        self._size: tuple[int, int] | None = None
        self._frames = 0
        self._closed = False
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise RunFolderError(f"cannot create {self.path.parent}: {err.strerror}") from None

    @property
    def frames_written(self) -> int:
        return self._frames

    @property
    def size(self) -> tuple[int, int] | None:
        """(height, width) of the video after padding, once the first frame is in."""
        return self._size

    @property
    def closed(self) -> bool:
        return self._closed

    def _open(self) -> Any:
        import imageio.v2 as iio

        try:
            return iio.get_writer(
                self.path,
                format="FFMPEG",
                mode="I",
                fps=self.fps,
                codec="libx264",
                pixelformat="yuv420p",
                quality=self.quality,
                macro_block_size=1,
                ffmpeg_log_level="error",
            )
        except Exception as err:
            raise RunFolderError(f"cannot open video {self.path}: {err}") from None

    def append(self, frame: Any) -> None:
        """Add one RGB ``uint8`` frame (H, W, 3)."""
        if self._closed:
            raise RunFolderError(f"video writer for {self.path} is closed")
        arr = np.asarray(frame)
        if arr.dtype != np.uint8:
            raise RunFolderError(f"video frames must be uint8 RGB, got dtype {arr.dtype}")
        if arr.ndim != 3 or arr.shape[2] not in (3, 4) or arr.shape[0] < 1 or arr.shape[1] < 1:
            raise RunFolderError(f"video frames must have shape (H, W, 3), got {arr.shape}")
        rgb = pad_to_even(np.ascontiguousarray(arr[:, :, :3]))
        size = (int(rgb.shape[0]), int(rgb.shape[1]))
        if self._size is None:
            self._size = size
            self._writer = self._open()
        elif size != self._size:
            raise RunFolderError(
                f"video frame {self._frames} is {arr.shape[0]}x{arr.shape[1]} (HxW); "
                f"the video is {self._size[0]}x{self._size[1]}"
            )
        try:
            self._writer.append_data(rgb)
        except Exception as err:
            raise RunFolderError(f"cannot write video frame to {self.path}: {err}") from None
        self._frames += 1

    def close(self) -> None:
        """Finish the file. Closing twice does nothing."""
        if self._closed:
            return
        self._closed = True
        if self._writer is not None:
            writer, self._writer = self._writer, None
            try:
                writer.close()
            except Exception as err:
                raise RunFolderError(f"cannot finish video {self.path}: {err}") from None

    def __enter__(self) -> VideoWriter:
        if self._closed:
            raise RunFolderError(f"video writer for {self.path} is closed")
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        if exc is None:
            self.close()
            return
        # the exception that ended the block is the one to report
        with contextlib.suppress(RunFolderError):
            self.close()


__all__ = ["DEFAULT_FPS", "VideoWriter", "pad_to_even"]


class FrameRecorder:
    """A loop recorder that renders one frame per control step into a :class:`VideoWriter`."""

    def __init__(self, writer: VideoWriter, render: Callable[[], Any]) -> None:
        self.writer = writer
        self.render = render

    def record_step(self, step: object) -> None:
        self.writer.append(self.render())

    def record_event(self, event: object, source: str | None) -> None:
        return None
