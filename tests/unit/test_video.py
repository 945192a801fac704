"""MP4 writing: frames round-trip through imageio with the right count and size."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mantagrid.errors import MissingExtraError, RunFolderError

pytest.importorskip("imageio")
pytest.importorskip("imageio_ffmpeg")

import imageio.v2 as iio

from mantagrid import video
from mantagrid.video import VideoWriter, pad_to_even


def _frame(i: int, height: int = 48, width: int = 64) -> np.ndarray:
    frame = np.zeros((height, width, 3), dtype=np.uint8)
    frame[:, : 6 * i + 2] = (255, 255, 255)  # a white bar growing with i
    return frame


def _read(path: Path) -> list[np.ndarray]:
    reader = iio.get_reader(path, format="FFMPEG")
    try:
        return [np.asarray(f) for f in reader.iter_data()]
    finally:
        reader.close()


def test_mp4_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "clip.mp4"
    with VideoWriter(path, fps=10) as writer:
        for i in range(10):
            writer.append(_frame(i))
        assert writer.frames_written == 10
    assert writer.closed
    frames = _read(path)
    assert len(frames) == 10
    assert all(f.shape == (48, 64, 3) for f in frames)
    # content survives (lossy, so compare coarsely): bar width grows 6 px per frame
    for i in (0, 4, 9):
        row = frames[i][24, :, 0].astype(int)
        bright = int((row > 128).sum())
        assert abs(bright - (6 * i + 2)) <= 2, (i, bright)
    reader = iio.get_reader(path, format="FFMPEG")
    meta = reader.get_meta_data()
    reader.close()
    assert meta["codec"] == "h264"
    assert meta["pix_fmt"].startswith("yuv420p")
    assert meta["fps"] == pytest.approx(10.0)


def test_odd_sizes_are_padded(tmp_path: Path) -> None:
    path = tmp_path / "odd.mp4"
    with VideoWriter(path) as writer:
        for i in range(3):
            writer.append(_frame(i, height=47, width=63))
        assert writer.size == (48, 64)
    frames = _read(path)
    assert len(frames) == 3
    assert frames[0].shape == (48, 64, 3)
    reader = iio.get_reader(path, format="FFMPEG")
    fps = reader.get_meta_data()["fps"]
    reader.close()
    assert fps == pytest.approx(video.DEFAULT_FPS)  # no fps given: the default reaches the file


def test_pad_to_even_repeats_edges() -> None:
    frame = np.arange(3 * 5 * 3, dtype=np.uint8).reshape(3, 5, 3)
    padded = pad_to_even(frame)
    assert padded.shape == (4, 6, 3)
    np.testing.assert_array_equal(padded[:3, :5], frame)
    np.testing.assert_array_equal(padded[3, :5], frame[2])
    np.testing.assert_array_equal(padded[:3, 5], frame[:, 4])
    even = np.zeros((4, 6, 3), dtype=np.uint8)
    assert pad_to_even(even) is even


def test_bad_frames_refused(tmp_path: Path) -> None:
    with VideoWriter(tmp_path / "bad.mp4") as writer:
        with pytest.raises(RunFolderError, match="uint8"):
            writer.append(np.zeros((48, 64, 3), dtype=np.float32))
        with pytest.raises(RunFolderError, match=r"shape \(H, W, 3\)"):
            writer.append(np.zeros((48, 64), dtype=np.uint8))
        writer.append(_frame(0))
        with pytest.raises(RunFolderError, match="the video is 48x64"):
            writer.append(_frame(0, height=32, width=32))
        assert writer.frames_written == 1
    with pytest.raises(RunFolderError, match="closed"):
        writer.append(_frame(1))
    assert len(_read(tmp_path / "bad.mp4")) == 1


def test_exception_inside_block_still_finishes_file(tmp_path: Path) -> None:
    path = tmp_path / "crash.mp4"
    with pytest.raises(KeyError), VideoWriter(path) as writer:
        for i in range(4):
            writer.append(_frame(i))
        raise KeyError("render failed")
    assert len(_read(path)) == 4


def test_missing_extra_names_install_command(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import importlib.util

    real_find_spec = importlib.util.find_spec

    def fake_find_spec(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "imageio_ffmpeg":
            return None
        return real_find_spec(name, *args, **kwargs)

    monkeypatch.setattr(importlib.util, "find_spec", fake_find_spec)
    with pytest.raises(MissingExtraError, match=r"pip install 'mantagrid\[viz\]'"):
        VideoWriter(tmp_path / "x.mp4")


def test_import_loads_no_imageio() -> None:
    code = "import sys, mantagrid.video; print('imageio' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"


def test_bad_fps_refused(tmp_path: Path) -> None:
    for fps in (0, -1.0, float("nan")):
        with pytest.raises(RunFolderError, match="fps"):
            VideoWriter(tmp_path / "x.mp4", fps=fps)
