"""The hardware backend end to end, over the real serial and UDP code paths.

A *rig* (:mod:`mantagrid.testing.rig`) is nine emulated boards (A0-A8, the real firmware
compiled for the host, one axis each, on ptys and TCP sockets), a NatNet server emulator on
loopback (free ports) and a :class:`~mantagrid.testing.kinematic.KinematicWorld` (the
mock's sliding point masses on the surface through the heights the boards *measured*,
streamed as mocap frames). A platform YAML pointing at them is written into ``tmp_path``
and loaded like a real one. Every rig stops its world thread, its server and its
processes on exit; the autouse fixture checks that no thread or process is left.

Pacing: ``platform.pace`` stays true (0.1 s of wall clock per apply), because the
emulated firmware and the world run in real time; the reach takes about 7 s of wall time.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import threading
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import closing, contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

pytest.importorskip("serial")

from typer.testing import CliRunner

from mantagrid.cli import app
from mantagrid.errors import (
    BoardDisconnectedError,
    ConfigError,
    HardwareConfigError,
    PlatformError,
    SceneError,
    StalledActuatorError,
)
from mantagrid.layout import Layout
from mantagrid.mocap.tracker import MocapCalibration
from mantagrid.objects import get_object
from mantagrid.platform.base import Observation, PlacedObject, Scene
from mantagrid.platform.checks import check_platform
from mantagrid.platform.hardware.config import (
    load_platform_config,
    parse_platform_config,
)
from mantagrid.platform.hardware.platform import HardwarePlatform
from mantagrid.platform.registry import backend_names, create_platform
from mantagrid.recording import StepRecord
from mantagrid.runtime.reach import ReachConfig, ReachTask, run_reach
from mantagrid.testing.firmware import build_target
from mantagrid.testing.kinematic import to_mocap_position, to_mocap_quaternion
from mantagrid.testing.rig import BOARD_IDS, LAYOUT, M0, SPHERE, Rig, open_rig

pytestmark = [
    pytest.mark.timeout(60),
    pytest.mark.skipif(os.name != "posix", reason="the emulator needs POSIX ptys"),
    pytest.mark.skipif(
        not any(shutil.which(c) for c in ("g++", "c++", "clang++")) and not os.environ.get("CXX"),
        reason="no C++ compiler to build the firmware emulator",
    ),
]

TARGET_IN_M1 = (0.15, 0.25)
EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "hardware" / "platform-2x2.yaml"
runner = CliRunner()


@pytest.fixture(scope="module")
def emulator() -> Path:
    return build_target("emulator").executable


@pytest.fixture(autouse=True)
def nothing_left_behind() -> Iterator[None]:
    yield
    deadline = time.monotonic() + 2.0
    names: list[str] = []
    while time.monotonic() < deadline:
        names = [
            t.name
            for t in threading.enumerate()
            if t.name.startswith(("natnet-", "kinematic-world"))
        ]
        if not names:
            break
        time.sleep(0.02)
    assert not names, f"threads left running: {names}"


# ---------------------------------------------------------------------- the rig
@contextmanager
def make_rig(
    tmp_path: Path,
    emulator: Path,
    *,
    stall: dict[str, float] | None = None,
    **platform: Any,
) -> Iterator[Rig]:
    with open_rig(tmp_path, emulator, stall=stall, **platform) as rig:
        yield rig
        assert not rig.world.errors, rig.world.errors
    assert not any(b.running for b in rig.boards)


@pytest.fixture
def rig(tmp_path: Path, emulator: Path) -> Iterator[Rig]:
    with make_rig(tmp_path, emulator) as made:
        yield made


def kinds(observations: list[Observation]) -> list[str]:
    return [e.kind for o in observations for e in o.events]


# ---------------------------------------------------------------------- config, registry
def test_the_example_platform_yaml_loads() -> None:
    config = load_platform_config(EXAMPLE)
    assert [b.id for b in config.hardware.boards] == BOARD_IDS
    assert config.mocap.objects["sphere"] == 1 and config.mocap.multicast_group is not None
    assert config.platform.control_period_s == 0.1 and config.platform.pace
    assert config.layout() == LAYOUT
    limits = config.actuator_limits()
    assert (limits.lower_m, limits.upper_m) == pytest.approx((-0.195, 0.195))


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        (lambda d: d["platform"].update(bogus=1), r"platform\.bogus: unknown key"),
        (lambda d: d["platform"].update(control_period_s=0), r"platform\.control_period_s"),
        (lambda d: d["platform"].update(homing="magic"), r"platform\.homing"),
        (lambda d: d["mocap"].update(objects={}), r"mocap\.objects"),
        (lambda d: d["mocap"].update(data_port=0), r"mocap\.data_port"),
        (lambda d: d.pop("mocap"), r"mocap: missing section"),
        (lambda d: d["boards"][3].update(port=d["boards"][2]["port"]), r"boards\[3\]\.port"),
        (lambda d: d["platform"].update(grid="3x3"), r"no board drives actuator\(s\) 9"),
        (lambda d: d.update(extra=1), r"extra: unknown key"),
    ],
)
def test_bad_platform_yaml_names_the_key(change: Callable[[Any], Any], needle: str) -> None:
    data = yaml.safe_load(EXAMPLE.read_text())
    change(data)
    with pytest.raises(HardwareConfigError, match=needle):
        parse_platform_config(data)


def test_the_hardware_backend_is_registered_and_needs_a_config() -> None:
    assert "hardware" in backend_names()
    with pytest.raises(ConfigError, match="--config FILE"):
        create_platform("hardware", LAYOUT, {"config": None})
    with pytest.raises(HardwareConfigError, match="describes a 2x2 platform"):
        create_platform("hardware", Layout(3, 3), {"config": EXAMPLE})
    platform = create_platform("hardware", LAYOUT, {"config": EXAMPLE})  # connects at reset
    assert isinstance(platform, HardwarePlatform) and platform.bus is None
    with pytest.raises(PlatformError, match="before reset"):
        platform.apply(platform.level())
    platform.close()


def test_the_inverse_calibration_round_trips() -> None:
    calibration = MocapCalibration(scale=0.001, translation_m=(0.1, -0.2, 0.3))
    p = np.array([0.25, -0.1, 0.72])
    assert calibration.position(to_mocap_position(calibration, p)) == pytest.approx(p)
    q = np.array([math.cos(0.3), 0.0, 0.0, math.sin(0.3)])
    assert calibration.quaternion(to_mocap_quaternion(calibration, q)) == pytest.approx(q)


class ObservationHook:
    """A loop recorder that hands every step's observation to a function."""

    def __init__(self, fn: Callable[[Observation], None]) -> None:
        self.fn = fn

    def record_step(self, step: StepRecord) -> None:
        self.fn(step.observation)

    def record_event(self, event: object, source: str | None) -> None:
        return None


# ---------------------------------------------------------------------- the acceptance run
def test_a_reach_task_over_emulated_boards_and_natnet(rig: Rig) -> None:
    scene_events: list[str] = []
    observations: list[Observation] = []

    def on_step(obs: Observation) -> None:
        observations.append(obs)
        scene_events.extend(e.kind for e in obs.events)

    with closing(rig.platform()) as platform:
        rig.place()
        started = time.monotonic()
        result = run_reach(
            platform,
            ReachTask(SPHERE, M0, TARGET_IN_M1),
            ReachConfig(mode="timed"),
            recorders=[ObservationHook(on_step)],
        )
        wall = time.monotonic() - started
        stats = platform.stats.summary()
        truth = rig.world.true_positions()["sphere"]
        assert platform.bus is not None
        link = {b: h.counters for b, h in platform.bus.health().items()}
    assert result.success, (result, scene_events)
    assert result.outcome == "reached" and result.transfers == 1
    assert result.modules_visited == [0, 1]
    assert result.final_position is not None
    assert LAYOUT.module_at(*result.final_position) == 1
    assert result.final_error_m is not None and result.final_error_m < 0.03
    # what the platform reported is what the world did (through NatNet and the calibration)
    assert observations[-1].objects["sphere"].position[:2] == pytest.approx(truth[:2], abs=0.01)
    # the actuators moved for real: the measured heights followed the commands
    raised = max(float(np.max(o.actuator_heights)) for o in observations)
    assert raised > 0.03
    # the links carried every frame intact, and any reply that came too late was recovered
    # by the driver's retry (the task reached). How many were late depends on the machine's
    # load (a stalled test process misses the 0.5 s deadline: seen once in CI, a 2 s stall),
    # and tests do not assert on wall-clock time; the pacing figures (10 Hz on the wall clock,
    # the round trips) are printed below and measured by benchmarks/serial_roundtrip.py
    assert stats["periods"] >= 1 and stats["overruns"] <= stats["periods"]
    for counters in link.values():
        assert counters["timeouts"] <= counters["retries"], link
        damage = ("checksum_errors", "malformed_replies", "damaged_requests", "refused")
        assert all(counters[k] == 0 for k in damage), link
    print(
        "\nemulated reach:",
        json.dumps(
            {"result": result.to_dict(), "wall_s": wall, "loop": stats, "events": scene_events}
        ),
    )


def test_the_platform_contract_checker_on_the_emulated_rig(rig: Rig) -> None:
    # apply before reset needs no hardware
    fresh = rig.platform()
    with pytest.raises(PlatformError):
        fresh.apply(fresh.level())
    fresh.close()
    platform = rig.platform()
    check_platform(platform, rig.place())  # reset, four applies, clamping, bad commands
    # what check_platform_factory would check beyond that, where it fits hardware: close
    platform.close()
    platform.close()
    assert platform.closed and platform.bus is None
    with pytest.raises(PlatformError):
        platform.apply(platform.level())
    with pytest.raises(PlatformError):
        platform.reset(rig.place())


# ---------------------------------------------------------------------- faults
@pytest.mark.timeout(60)  # the link's deadlines bound the wait for a dead board
def test_a_board_that_disappears_stops_the_others(rig: Rig) -> None:
    scene = rig.place()
    with closing(rig.platform()) as platform:
        platform.reset(scene)
        for _ in range(2):
            platform.apply(platform.level())
        before = {b: len(rig.wire.written[rig.url(b)]) for b in BOARD_IDS}
        rig.boards[4].kill()
        with pytest.raises(BoardDisconnectedError, match="A4"):
            for _ in range(5):
                platform.apply(platform.level())
        report = platform.last_stop
        assert report is not None
        assert sorted(report.stopped) == [b for b in BOARD_IDS if b != "A4"]
        assert "A4" in report.unreachable
        for board_id in BOARD_IDS:
            if board_id != "A4":
                assert "STOP" in rig.wire.commands(rig.url(board_id), before[board_id])
        logged = [e.kind for e in platform.fault_log]
        assert "board_disconnected" in logged and "safe_stop" in logged
        with pytest.raises(BoardDisconnectedError):  # still gone: reset cannot reconnect it
            platform.reset(scene)


def test_sigterm_mid_reach_stops_every_board_and_records_every_period(
    rig: Rig, tmp_path: Path
) -> None:
    """SIGTERM as a scheduler sends it, inside a reach on the hardware backend: the period
    in progress is finished and recorded, the folder is marked, every board gets STOP."""
    from mantagrid.interrupts import Interrupted, stop_on_signals
    from mantagrid.recording import RunFolder, RunRecorder, read_metadata, read_trajectory

    sent_at: dict[str, int] = {}
    periods = [0]

    def on_step(obs: Observation) -> None:
        periods[0] += 1
        if periods[0] == 5:
            sent_at.update({b: len(rig.wire.written[rig.url(b)]) for b in BOARD_IDS})
            os.kill(os.getpid(), signal.SIGTERM)

    folder_path = tmp_path / "run"
    rig.place()
    with (
        pytest.raises(Interrupted),
        stop_on_signals(),
        closing(rig.platform()) as platform,
        RunFolder(folder_path) as folder,
    ):
        run_reach(
            platform,
            ReachTask(SPHERE, M0, TARGET_IN_M1),
            ReachConfig(mode="timed"),
            recorders=[RunRecorder(folder), ObservationHook(on_step)],
        )
    assert periods[0] == 5  # no period ran after the signal
    assert read_trajectory(folder_path).num_rows == 5  # the one in progress was recorded
    assert read_metadata(folder_path)["status"] == "interrupted: SIGTERM"
    for board_id in BOARD_IDS:  # every actuator brought to a safe stop
        assert "STOP" in rig.wire.commands(rig.url(board_id), sent_at[board_id])


@pytest.mark.parametrize("board_id", ["A3", "A4"])  # a pty board and a TCP board
def test_a_board_replugged_between_tasks_is_reconnected_by_the_next_reset(
    tmp_path: Path, emulator: Path, board_id: str
) -> None:
    """The cable pulled and plugged back while nothing was sent: the host's end of the
    port still looks open, and the next reset must reconnect and home the board."""
    with make_rig(tmp_path, emulator, stable_ports=True) as rig:
        scene = rig.place()
        with closing(rig.platform()) as platform:
            platform.reset(scene)
            platform.apply(platform.level())
            conn = platform.bus.connections[board_id] if platform.bus else None
            assert conn is not None
            rig.replug(board_id)
            assert conn.connected  # nobody has told the host
            platform.reset(scene)  # used to raise BoardDisconnectedError once
            platform.apply(platform.level())
            assert conn.connected


def test_a_stalled_actuator_stops_all_and_can_be_cleared(tmp_path: Path, emulator: Path) -> None:
    # A8's upward steps are lost above 0.28 m (platform height +0.08 m)
    with make_rig(tmp_path, emulator, stall={"A8": 0.28}) as rig:
        scene = rig.place()
        with closing(rig.platform()) as platform:
            platform.reset(scene)
            up = platform.level()
            up[8] = 0.15
            with pytest.raises(StalledActuatorError, match="8"):
                for _ in range(40):
                    platform.apply(up)
            assert "actuator_stalled" in [e.kind for e in platform.fault_log]
            assert platform.last_stop is not None and platform.last_stop.all_stopped
            with pytest.raises(StalledActuatorError):  # reset refuses a latched fault
                platform.reset(scene)
            platform.clear_faults()
            obs = platform.reset(scene)  # downwards the axis is free again
            assert abs(obs.actuator_heights[8]) < 0.002


def test_a_stall_under_on_stall_degrade_marks_the_actuator_dead_and_goes_on(
    tmp_path: Path, emulator: Path
) -> None:
    # the same stall (A8 above +0.08 m), with the platform YAML asking for degraded mode
    with make_rig(tmp_path, emulator, stall={"A8": 0.28}, on_stall="degrade") as rig:
        scene = rig.place()
        with closing(rig.platform()) as platform:
            platform.reset(scene)
            up = platform.level()
            up[8] = 0.15
            observations = [platform.apply(up) for _ in range(40)]  # no raise
            dead = [e for o in observations for e in o.events if e.kind == "actuator_dead"]
            assert len(dead) == 1 and dead[0].data["actuators"] == [8]
            stuck = platform.dead_actuators.stuck_m[8]
            assert 0.05 < stuck < 0.1  # where it stalled, below the commanded 0.15
            stalled = [e for e in platform.fault_log if e.kind == "actuator_stalled"]
            assert stalled and stalled[0].data["degraded"]
            # the other actuators still follow their commands; A8 is held where it stopped
            down = np.full(platform.n_actuators, -0.05)
            for _ in range(15):
                obs = platform.apply(down)
            assert obs.applied_commands[8] == pytest.approx(stuck)
            assert obs.actuator_heights[8] == pytest.approx(stuck, abs=0.005)
            others = np.delete(obs.actuator_heights, 8)
            assert np.allclose(others, -0.05, atol=0.005)


def test_damaged_and_truncated_frames_are_counted_and_survived(rig: Rig) -> None:
    scene = rig.place()
    with closing(rig.platform()) as platform:
        platform.reset(scene)
        url = rig.url("A2")
        sent = len(rig.wire.written[url])
        rig.wire.damage_writes[url] = {sent + 3: "corrupt", sent + 8: "truncate"}
        rig.wire.damage_reads[rig.url("A6")] = [1]
        observations = [platform.apply(platform.level()) for _ in range(12)]
    seen = kinds(observations)
    errors = [e for o in observations for e in o.events if e.kind == "frame_error"]
    by_board: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    for event in errors:
        for key, value in event.data.items():
            if key != "board":
                by_board[event.data["board"]][key] += value
    # A2: the corrupted request was refused (ERR CHECKSUM) and sent again; the truncated
    # one got no answer and was sent again after the reply timeout. A6: a damaged reply.
    assert by_board["A2"]["damaged_requests"] == 1 and by_board["A2"]["retries"] >= 2
    assert by_board["A6"]["checksum_errors"] + by_board["A6"]["malformed_replies"] >= 1
    # Boards collected after a slow one can time out too (see docs/hardware/platform.md).
    assert "control_overrun" in seen  # a reply timeout (0.2 s) is longer than the period
    assert len(observations) == 12
    assert all(o.objects["sphere"].valid for o in observations)


def test_ctrl_c_inside_apply_brings_every_actuator_to_a_safe_stop(rig: Rig) -> None:
    armed = [False]

    def sleep(seconds: float) -> None:
        if armed[0]:
            raise KeyboardInterrupt
        time.sleep(seconds)

    scene = rig.place()
    with closing(rig.platform(sleep=sleep)) as platform:
        interrupt_twice(rig, platform, scene, armed)


def interrupt_twice(rig: Rig, platform: HardwarePlatform, scene: Scene, armed: list[bool]) -> None:
    """Ctrl-C while pacing, then while waiting for a reply; then close."""
    platform.reset(scene)
    platform.apply(platform.level())
    before = {b: len(rig.wire.written[rig.url(b)]) for b in BOARD_IDS}
    armed[0] = True
    with pytest.raises(KeyboardInterrupt):
        platform.apply(platform.level())
    for board_id in BOARD_IDS:
        assert "STOP" in rig.wire.commands(rig.url(board_id), before[board_id])
    assert platform.last_stop is not None and platform.last_stop.all_stopped
    assert [e.kind for e in platform.fault_log][-2:] == ["interrupted", "safe_stop"]
    # Ctrl-C in the middle of an exchange (waiting for A3's reply, A4-A8 still in flight)
    armed[0] = False
    platform.reset(scene)
    before = {b: len(rig.wire.written[rig.url(b)]) for b in BOARD_IDS}
    rig.wire.interrupt_reads.add(rig.url("A3"))
    with pytest.raises(KeyboardInterrupt):
        platform.apply(platform.level())
    assert platform.last_stop is not None and platform.last_stop.all_stopped
    for board_id in BOARD_IDS:
        assert rig.wire.commands(rig.url(board_id), before[board_id])[-1] == "STOP"
    # close() stops every board again, then releases the ports and the mocap
    before = {b: len(rig.wire.written[rig.url(b)]) for b in BOARD_IDS}
    platform.close()
    for board_id in BOARD_IDS:
        assert rig.wire.commands(rig.url(board_id), before[board_id]) == ["STOP"]
    assert platform.bus is None and platform.tracker is None


def test_mocap_stopping_mid_run_ends_the_reach_as_stale_tracking(rig: Rig) -> None:
    seen: list[str] = []
    steps = [0]

    def on_step(obs: Observation) -> None:
        seen.extend(e.kind for e in obs.events)
        steps[0] += 1
        if steps[0] == 5:
            rig.server.stop()

    with closing(rig.platform()) as platform:
        rig.place()
        result = run_reach(
            platform,
            ReachTask(SPHERE, M0, TARGET_IN_M1),
            ReachConfig(mode="timed", stale_wait_s=1.0),
            recorders=[ObservationHook(on_step)],
        )
    assert result.outcome == "stale_tracking" and not result.success
    assert "mocap_stale" in seen
    # bounded: the executor waited its stale_wait_s of platform time, not forever
    assert result.time_s < 10.0


def test_an_occluded_rigid_body_is_invalid_then_found(rig: Rig) -> None:
    with closing(rig.platform()) as platform:
        platform.reset(rig.place())
        rig.world.hide("sphere")
        hidden = [platform.apply(platform.level()) for _ in range(3)]
        rig.world.show("sphere")
        shown = [platform.apply(platform.level()) for _ in range(3)]
    assert not hidden[-1].objects["sphere"].valid
    assert hidden[-1].objects["sphere"].position[:2] == pytest.approx(M0, abs=0.01)  # last good
    assert kinds(hidden).count("rigid_body_lost") == 1
    assert "mocap_stale" not in kinds(hidden)
    assert shown[-1].objects["sphere"].valid and "rigid_body_found" in kinds(shown)


def test_reset_checks_the_scene_against_the_tracker(rig: Rig) -> None:
    with closing(rig.platform()) as platform:
        placed = rig.place()
        cube = Scene((PlacedObject(get_object("cube"), *LAYOUT.module_center(3)),))
        with pytest.raises(SceneError, match="no rigid body"):
            platform.reset(cube)
        off = (M0[0] + 0.1, M0[1])
        obs = platform.reset(Scene((PlacedObject(SPHERE, *off),)))
        mismatch = [e for e in obs.events if e.kind == "start_mismatch"]
        assert len(mismatch) == 1 and mismatch[0].data["distance_m"] == pytest.approx(0.1, abs=0.01)
        assert obs.objects["sphere"].valid and obs.time_s == 0.0
        rig.world.hide("sphere")
        with pytest.raises(SceneError, match="does not see sphere"):
            platform.reset(placed)


# ---------------------------------------------------------------------- mantagrid hw check
def test_hw_check_reports_nine_boards_and_the_object_then_a_missing_board(rig: Rig) -> None:
    rig.place()
    result = runner.invoke(app, ["hw", "check", "--config", str(rig.path), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["ok"] and report["problems"] == []
    assert [b["id"] for b in report["boards"]] == BOARD_IDS
    for board in report["boards"]:
        assert board["connected"] and board["firmware"] == "1.0.0" and board["axes"] == 1
        assert board["faults"] == {} and board["link_counters"]["timeouts"] == 0
        assert len(board["heights_m"]) == 1  # not homed: relative to the power-up angle
        assert board["flags"][str(BOARD_IDS.index(board["id"]))] == ["NOT_HOMED"]
    (sphere,) = report["objects"]
    assert sphere["name"] == "sphere" and sphere["rigid_body"] == 1 and sphere["tracked"]
    assert sphere["position_m"][:2] == pytest.approx(list(M0), abs=0.005)

    table = runner.invoke(app, ["hw", "check", "--config", str(rig.path)])
    assert table.exit_code == 0 and "ready" in table.stdout

    rig.boards[3].kill()
    missing = runner.invoke(app, ["hw", "check", "--config", str(rig.path), "--json"])
    assert missing.exit_code == 1
    report = json.loads(missing.stdout)
    assert not report["ok"]
    assert [b["id"] for b in report["boards"] if not b["connected"]] == ["A3"]
    assert any("A3" in line for line in report["problems"])
    assert report["objects"][0]["tracked"]


def test_hw_check_with_a_bad_config_is_one_line_and_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(EXAMPLE.read_text().replace("level_timeout_s: 10.0", "level_timeout_s: -1"))
    result = runner.invoke(app, ["hw", "check", "--config", str(bad)])
    assert result.exit_code == 2
    assert result.stderr.strip().count("\n") == 0
    assert "platform.level_timeout_s" in result.stderr


def test_mantagrid_reach_runs_on_the_hardware_backend(rig: Rig, tmp_path: Path) -> None:
    # The CLI builds the platform with the default factories (real pyserial, real NatNet
    # client); nothing feeds the measured heights to the world here, so the sphere stays
    # put and the short task times out: this checks the wiring, the acceptance test above
    # the control.
    rig.place()
    args = ["reach", "--backend", "hardware", "--config", str(rig.path), "--mode", "timed"]
    args += ["--object", "sphere", "--target", "0.15,0.25", "--timeout-s", "1.0"]
    result = runner.invoke(app, [*args, "--runs-dir", str(tmp_path / "runs"), "--json"])
    assert result.exit_code == 1, result.output
    report = json.loads(result.stdout)
    assert report["outcome"] == "timeout"
    config = yaml.safe_load((Path(report["run_dir"]) / "config.yaml").read_text())
    assert config["platform"]["backend"] == "HardwarePlatform"
    assert config["platform"]["mocap"]["objects"] == {"sphere": 1}
    without = runner.invoke(app, ["reach", "--backend", "hardware", "--target", "0.15,0.25"])
    assert isinstance(without.exception, ConfigError)
