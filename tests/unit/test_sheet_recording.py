"""The sheet recorder (``recording/sheet.py``): every K periods, parts on its clock, every
part on disk complete, the buffer written when a run ends by an exception, its reader's
one-line errors, the default rate, and no recorder for a backend without a mesh."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mantagrid.errors import RunFolderError
from mantagrid.layout import Layout
from mantagrid.platform.base import Observation
from mantagrid.recording import RunFolder, StepRecord
from mantagrid.recording.sheet import SheetRecorder, default_every, read_sheet
from mantagrid.viewer.live_frames import grid_faces

FACES = grid_faces(2, 3)  # 6 vertices


def step(k: int) -> StepRecord:
    obs = Observation(0.1 * (k + 1), {}, np.zeros(4), np.zeros(4))
    return StepRecord(obs, np.zeros(4))


def vertices(k: int) -> np.ndarray:
    return np.arange(18, dtype=float).reshape(6, 3) + 0.5 * k


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def feed(recorder: SheetRecorder, steps: range, counter: list[int], clock: Clock) -> None:
    for k in steps:
        counter[0] = k
        recorder.record_step(step(k))
        clock.now += 0.25  # four periods per second of wall time


def test_a_mesh_every_k_periods_and_a_part_per_interval(tmp_path: Path) -> None:
    clock, counter = Clock(), [0]
    recorder = SheetRecorder(
        tmp_path / "sheet", lambda: vertices(counter[0]), FACES, every=3, clock=clock
    )
    feed(recorder, range(12), counter, clock)  # samples at steps 0, 3, 6, 9
    parts_while_running = sorted((tmp_path / "sheet").glob("part-*.npz"))
    # a part once a second of the clock has passed, at a sampled step: step 6 (1.5 s)
    assert [p.name for p in parts_while_running] == ["part-00000.npz"]
    with np.load(parts_while_running[0]) as data:  # complete: steps 0, 3 and 6
        np.testing.assert_allclose(data["time_s"], [0.1, 0.4, 0.7])
    assert recorder.samples_written == 4  # step 9's mesh is buffered
    recorder.close()
    assert recorder.parts_written == 2
    sheet = read_sheet(tmp_path)
    assert sheet is not None
    np.testing.assert_allclose(sheet.time_s, [0.1, 0.4, 0.7, 1.0, 1.2])  # and the last step
    for j, k in enumerate((0, 3, 6, 9, 11)):
        np.testing.assert_array_equal(sheet.vertices[j], vertices(k).astype(np.float32))
    np.testing.assert_array_equal(sheet.faces, FACES)
    assert recorder.samples_written == 5
    with pytest.raises(RunFolderError, match="closed"):
        recorder.record_step(step(12))


def test_a_run_ended_by_an_exception_keeps_its_buffered_meshes(tmp_path: Path) -> None:
    counter = [0]
    with pytest.raises(RuntimeError), RunFolder(tmp_path / "run") as folder:
        recorder = SheetRecorder(folder.path / "sheet", lambda: vertices(counter[0]), FACES)
        with recorder:
            for k in range(5):
                counter[0] = k
                recorder.record_step(step(k))
            raise RuntimeError("the simulation blew up")
    assert not list((tmp_path / "run" / "sheet").glob(".*.tmp"))
    sheet = read_sheet(tmp_path / "run")
    assert sheet is not None
    np.testing.assert_allclose(sheet.time_s, [0.1, 0.3, 0.5])  # default: every 2 periods


def test_bad_recorder_arguments_are_refused(tmp_path: Path) -> None:
    with pytest.raises(RunFolderError, match="every N >= 1"):
        SheetRecorder(tmp_path, lambda: vertices(0), FACES, every=0)
    with pytest.raises(RunFolderError, match=r"\(F, 3\)"):
        SheetRecorder(tmp_path, lambda: vertices(0), np.zeros((4, 2)))
    flat = SheetRecorder(tmp_path, lambda: np.zeros(18), FACES)
    with pytest.raises(RunFolderError, match=r"\(V, 3\)"):
        flat.record_step(step(0))
    few = SheetRecorder(tmp_path, lambda: np.zeros((3, 3)), FACES)
    with pytest.raises(RunFolderError, match=r"outside 0\.\.2"):
        few.record_step(step(0))


def _recorded(path: Path, n: int = 4) -> Path:
    counter = [0]
    recorder = SheetRecorder(path / "sheet", lambda: vertices(counter[0]), FACES, every=1)
    for k in range(n):
        counter[0] = k
        recorder.record_step(step(k))
        recorder.flush()
    recorder.close()
    return path


def test_the_reader_is_none_without_a_sheet_and_one_line_on_damage(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    assert read_sheet(tmp_path / "empty") is None
    damaged = _recorded(tmp_path / "damaged")
    (damaged / "sheet" / "part-00001.npz").write_bytes(b"half a zip")
    with pytest.raises(RunFolderError, match="cannot read sheet part") as info:
        read_sheet(damaged)
    assert "\n" not in str(info.value)
    shuffled = _recorded(tmp_path / "shuffled")
    parts = shuffled / "sheet"
    (parts / "part-00000.npz").rename(parts / "part-00009.npz")
    with pytest.raises(RunFolderError, match="increasing time"):
        read_sheet(shuffled)
    faceless = _recorded(tmp_path / "faceless")
    (faceless / "sheet" / "faces.npy").unlink()
    with pytest.raises(RunFolderError, match="cannot read"):
        read_sheet(faceless)


def test_the_default_rate_keeps_to_the_budget() -> None:
    assert default_every(121, 0.1) == 2  # 2x2 taut: 5 meshes per second
    assert default_every(289, 0.1) == 2  # 2x2 draped
    assert default_every(1225, 0.1) == 5  # 8x8 taut: 14.7 KB a mesh, 29 KB/s
    assert default_every(4489, 0.1) == 17  # 16x16 taut
    for n in (121, 1225, 4489, 20_000):
        every = default_every(n, 0.1)
        assert n * 12 * 10 / every <= 32 * 1024 or every == 2


def test_no_sheet_recorder_for_a_backend_without_a_mesh(tmp_path: Path) -> None:
    from mantagrid.platform.mock import MockPlatform
    from mantagrid.runtime.sheet_recording import sheet_recorder

    with RunFolder(tmp_path / "run") as folder, MockPlatform(Layout(1, 1)) as platform:
        assert sheet_recorder(platform, folder) is None
    assert not (tmp_path / "run" / "sheet").exists()
