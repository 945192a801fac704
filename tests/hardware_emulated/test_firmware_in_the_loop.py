"""The real firmware, compiled for the host, driven by the real serial driver.

Each test starts one or more emulator processes (``mantagrid.testing.firmware``)
and talks to them through pyserial over a pseudo-terminal or ``socket://``. Every process
is stopped by its context manager; every read has a timeout. Skipped without a C++
compiler or pyserial.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("serial")

from mantagrid.drivers.board import BoardConnection
from mantagrid.drivers.bus import ActuatorBus
from mantagrid.drivers.config import HardwareConfig, parse_hardware_config
from mantagrid.drivers.link import BoardLink, SerialTransport, open_serial
from mantagrid.drivers.protocol import (
    AxisFlag,
    Reply,
    encode_request,
    parse_request,
)
from mantagrid.errors import (
    BoardDisconnectedError,
    BoardError,
    BoardRefusedError,
    EncoderFaultError,
    StalledActuatorError,
)
from mantagrid.testing.firmware import EmulatedBoard, build_target
from mantagrid.testing.firmware import main as firmware_main

pytestmark = [
    pytest.mark.timeout(60),
    pytest.mark.skipif(os.name != "posix", reason="the emulator needs POSIX ptys"),
    pytest.mark.skipif(
        not any(shutil.which(c) for c in ("g++", "c++", "clang++")) and not os.environ.get("CXX"),
        reason="no C++ compiler to build the firmware emulator",
    ),
]

TRANSPORTS = ["pty", "tcp"]
TOLERANCE_M = 0.001


@pytest.fixture(scope="module")
def emulator() -> Path:
    """The emulator executable, built once (and cached across runs)."""
    result = build_target("emulator")
    assert result.warnings == "", (
        f"the firmware emulator build is not warning-free:\n{result.warnings}"
    )
    return result.executable


def hardware_config(boards: list[dict[str, Any]], **top: Any) -> HardwareConfig:
    data: dict[str, Any] = {
        "boards": boards,
        "timeouts": {"ready_s": 2.0, "reply_s": 0.2, "retries": 2},
        "watchdog_s": 0.5,
        "poll_rate_hz": 20,
    }
    data.update(top)
    return parse_hardware_config(data)


def board_entry(board_id: str, url: str, actuators: list[int], **axis: Any) -> dict[str, Any]:
    return {
        "id": board_id,
        "port": url,
        "axes": {i: {"actuator": a, **axis} for i, a in enumerate(actuators)},
    }


def wait_until(predicate: Callable[[], bool], timeout_s: float, poll_s: float = 0.05) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll_s)
    return predicate()


class RecordingTransport:
    """Wraps a real transport and keeps every frame written (optionally damaging one)."""

    def __init__(self, inner: SerialTransport, corrupt_next: list[bool]) -> None:
        self.inner = inner
        self.written: list[bytes] = []
        self.corrupt_next = corrupt_next

    @property
    def timeout(self) -> float | None:
        return self.inner.timeout

    @timeout.setter
    def timeout(self, value: float | None) -> None:
        self.inner.timeout = value

    @property
    def in_waiting(self) -> int:
        return self.inner.in_waiting

    def read(self, size: int = 1) -> bytes:
        return self.inner.read(size)

    def write(self, data: bytes, /) -> int | None:
        self.written.append(data)
        if self.corrupt_next and self.corrupt_next.pop():
            data = data[:2] + (b"X" if data[2:3] != b"X" else b"Y") + data[3:]
        return self.inner.write(data)

    def reset_input_buffer(self) -> None:
        self.inner.reset_input_buffer()

    def close(self) -> None:
        self.inner.close()


@pytest.fixture
def recorder() -> Iterator[
    tuple[Callable[[str, int, float], SerialTransport], list[RecordingTransport], list[bool]]
]:
    made: list[RecordingTransport] = []
    corrupt: list[bool] = []

    def factory(url: str, baud: int, timeout: float) -> SerialTransport:
        transport = RecordingTransport(open_serial(url, baud, timeout), corrupt)
        made.append(transport)
        return transport

    yield factory, made, corrupt


# ---------------------------------------------------------------------- C++ unit tests
def test_firmware_unit_tests_pass() -> None:
    result = build_target("tests")
    assert result.warnings == "", f"firmware sources are not warning-free:\n{result.warnings}"
    done = subprocess.run(
        [str(result.executable)], capture_output=True, text=True, timeout=60, check=False
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert " 0 failed" in done.stdout


def test_the_command_line_builds_what_the_tests_build(
    emulator: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    # `python -m mantagrid.testing.firmware` is how humans build: the same cached programs.
    assert firmware_main(["build"]) == 0
    assert capfd.readouterr().out.strip() == str(emulator)
    assert firmware_main(["test"]) == 0
    assert " 0 failed" in capfd.readouterr().out


# ---------------------------------------------------------------------- in the loop
@pytest.mark.parametrize("transport", TRANSPORTS)
def test_identify(emulator: Path, transport: str) -> None:
    with EmulatedBoard("A3", axes=2, transport=transport, executable=emulator) as board:  # type: ignore[arg-type]
        config = hardware_config([board_entry("A3", board.url, [3, 4])])
        conn = BoardConnection(config.boards[0], timeouts=config.timeouts)
        with conn:
            assert conn.link.saw_ready
            assert conn.identity is not None
            assert (conn.identity.board_id, conn.identity.firmware, conn.identity.axes) == (
                "A3",
                "1.0.0",
                2,
            )
            states = conn.read_state()
            assert [s.axis for s in states] == [0, 1]
            assert all(AxisFlag.NOT_HOMED in s.flags for s in states)
            assert conn.link.counters.timeouts == 0


def test_wrong_board_on_the_port(emulator: Path) -> None:
    with EmulatedBoard("A3", executable=emulator) as board:
        config = hardware_config([board_entry("A4", board.url, [4])])
        conn = BoardConnection(config.boards[0], timeouts=config.timeouts)
        with pytest.raises(BoardError, match=r"says it is 'A3'.*expects 'A4'"):
            conn.open()
        assert not conn.connected


@pytest.mark.parametrize("transport", TRANSPORTS)
def test_targets_followed(emulator: Path, transport: str) -> None:
    with (
        EmulatedBoard("A0", axes=1, transport=transport, executable=emulator) as b0,  # type: ignore[arg-type]
        EmulatedBoard("A1", axes=3, transport=transport, executable=emulator) as b1,  # type: ignore[arg-type]
    ):
        config = hardware_config(
            [board_entry("A0", b0.url, [0]), board_entry("A1", b1.url, [1, 2, 3])]
        )
        with ActuatorBus(config) as bus:
            bus.home("zero")
            wanted = {0: -0.15, 1: -0.1, 2: -0.18, 3: -0.12}
            result = bus.set_heights(wanted)
            assert result.clamped == {}
            assert result.applied_m == pytest.approx(wanted)

            def settled() -> bool:
                states = bus.read_states()
                return all(
                    abs(states[a].height_m - h) < TOLERANCE_M
                    and AxisFlag.MOVING not in states[a].flags
                    for a, h in wanted.items()
                )

            assert wait_until(settled, timeout_s=3.0), bus.read_states()
            heights = bus.read_heights()
            assert heights == pytest.approx(wanted, abs=TOLERANCE_M)
            health = bus.health(query_firmware=True)
            assert all(h.connected for h in health.values())
            assert all(h.counters["timeouts"] == 0 for h in health.values())
            assert all(
                h.firmware_counters == {k: 0 for k in ("cks", "mal", "unk", "ovf", "ref", "wdt")}
                for h in health.values()
            )


def test_watchdog_stops_motor(emulator: Path) -> None:
    with EmulatedBoard("A0", executable=emulator) as board:
        config = hardware_config([board_entry("A0", board.url, [0])], watchdog_s=0.3)
        with ActuatorBus(config) as bus:
            bus.home("zero")
            bus.set_heights({0: 0.15})  # 0.35 m up: about 2.5 s of travel
            time.sleep(0.9)  # no command for longer than the watchdog
            stopped = bus.read_states()[0]
            assert AxisFlag.WATCHDOG in stopped.flags
            assert stopped.target_m < 0.1  # the target was replaced by the stopping point
            time.sleep(0.3)
            later = bus.read_states()[0]
            assert abs(later.height_m - stopped.height_m) < TOLERANCE_M
            assert not later.flags & AxisFlag.MOVING
            assert bus.connections["A0"].firmware_counters()["wdt"] == 1  # one stop of motion
            # A new target resumes motion and clears the flag.
            bus.set_heights({0: stopped.height_m + 0.01})
            assert AxisFlag.WATCHDOG not in bus.read_states()[0].flags


def test_soft_limits_refused_by_firmware_and_never_sent(emulator: Path, recorder: Any) -> None:
    factory, made, _ = recorder
    with EmulatedBoard("A0", executable=emulator) as board:
        config = hardware_config([board_entry("A0", board.url, [0], soft_limits_m=[0.01, 0.3])])
        with ActuatorBus(config, transport_factory=factory) as bus:
            bus.home("zero")
            conn = bus.connections["A0"]
            # The firmware got the YAML limits (LIM) and refuses beyond them on its own.
            with pytest.raises(BoardRefusedError, match="LIMIT") as refused:
                conn.link.request("TGT", 0, 350000)
            assert refused.value.code == "LIMIT" and refused.value.axis == 0
            # The driver clamps instead of sending it, and says so.
            before = len(made[0].written)
            result = bus.set_heights({0: 0.15})  # hardware 0.35 m > 0.3 m
            assert list(result.clamped) == [0]
            assert result.clamped[0] == pytest.approx((0.15, 0.1))
            sent = [parse_request(w) for w in made[0].written[before:]]
            targets = [r for r in sent if r.command == "TGT"]
            assert [r.args for r in targets] == [("0", "300000")]
            assert conn.link.counters.clamped_targets == 1
            assert conn.link.counters.refused == 1


def test_checksum_errors_survived(emulator: Path, recorder: Any) -> None:
    factory, _, corrupt = recorder
    with EmulatedBoard("A0", executable=emulator) as board:
        config = hardware_config([board_entry("A0", board.url, [0])])
        with ActuatorBus(config, transport_factory=factory) as bus:
            conn = bus.connections["A0"]
            # A corrupted frame sent raw: the board answers CHECKSUM and counts it.
            frame = bytearray(encode_request(999, "ID"))
            frame[0] = ord("8")
            conn.link.write_raw(bytes(frame))
            reply = conn.link.read_reply_raw(timeout_s=1.0)
            assert isinstance(reply, Reply) and reply.code == "CHECKSUM"
            assert conn.identify().board_id == "A0"
            assert conn.firmware_counters()["cks"] == 1
            # A frame damaged on its way: the driver sends it again and carries on.
            corrupt.append(True)
            assert conn.read_state()
            assert conn.link.counters.damaged_requests == 1
            assert conn.link.counters.retries == 1
            assert conn.firmware_counters()["cks"] == 2
            assert bus.health()["A0"].counters["damaged_requests"] == 1


def test_stall_reported(emulator: Path) -> None:
    with EmulatedBoard("A0", stall={0: None}, executable=emulator) as board:
        config = hardware_config([board_entry("A0", board.url, [0])])
        with ActuatorBus(config) as bus:
            bus.home("zero")
            bus.set_heights({0: -0.05})
            with pytest.raises(StalledActuatorError, match=r"actuator\(s\) 0 .*stall"):
                deadline = time.monotonic() + 3.0
                while time.monotonic() < deadline:
                    bus.read_heights()
                    time.sleep(0.05)
            health = bus.health()["A0"]
            assert "STALL" in health.faults[0]
            state = bus.read_states()[0]
            assert state.stalled and AxisFlag.DISABLED in state.flags
            # the board refuses the target (ERR FAULT); the bus names the latched fault
            with pytest.raises(StalledActuatorError, match="stall") as refused:
                bus.set_heights({0: -0.1})
            assert isinstance(refused.value.__context__, BoardRefusedError)
            assert refused.value.__context__.code == "FAULT"
            bus.clear_faults()
            bus.enable_all()
            assert not bus.read_states()[0].stalled


def test_lost_encoder_reported(emulator: Path) -> None:
    with EmulatedBoard("A0", lost_encoder={0: 0.6}, executable=emulator) as board:
        config = hardware_config([board_entry("A0", board.url, [0])])
        with ActuatorBus(config) as bus:
            bus.home("zero")
            with pytest.raises(EncoderFaultError, match="encoder"):
                deadline = time.monotonic() + 3.0
                while time.monotonic() < deadline:
                    bus.read_heights()
                    time.sleep(0.05)


def test_sensorless_homing(emulator: Path) -> None:
    with EmulatedBoard("A0", start_m={0: 0.03}, executable=emulator) as board:
        config = hardware_config([board_entry("A0", board.url, [0])])
        with ActuatorBus(config) as bus:
            bus.home("stall", speed_m_s=0.05, timeout_s=5.0)
            lower = bus.height_limits(0)[0]  # it backs off to the lower soft limit
            assert wait_until(lambda: abs(bus.read_heights()[0] - lower) < TOLERANCE_M, 2.0)


@pytest.mark.timeout(60)  # the link's deadlines bound the wait for a dead board
@pytest.mark.parametrize("transport", TRANSPORTS)
def test_killed_board_is_disconnected(emulator: Path, transport: str) -> None:
    with (
        EmulatedBoard("A0", transport=transport, executable=emulator) as b0,  # type: ignore[arg-type]
        EmulatedBoard("A1", transport=transport, executable=emulator) as b1,  # type: ignore[arg-type]
    ):
        config = hardware_config([board_entry("A0", b0.url, [0]), board_entry("A1", b1.url, [1])])
        with ActuatorBus(config) as bus:
            bus.home("zero")
            bus.set_heights({0: -0.15, 1: -0.15})
            b1.kill()
            with pytest.raises(BoardDisconnectedError, match="A1"):
                bus.read_heights()
            health = bus.health()
            assert health["A0"].connected and not health["A1"].connected
            assert health["A1"].last_error
            # The survivor was told to stop; stopping again reports the lost board.
            report = bus.stop_all()
            assert report.stopped == ("A0",) and "A1" in report.unreachable
            with pytest.raises(BoardDisconnectedError):
                bus.set_heights({1: 0.0})


def test_reconnect_resets_the_board(emulator: Path) -> None:
    with EmulatedBoard("A0", executable=emulator) as board:
        config = hardware_config([board_entry("A0", board.url, [0])])
        conn = BoardConnection(config.boards[0], timeouts=config.timeouts)
        with conn:
            conn.zero(0, 0.0)
            assert conn.read_state()[0].homed
            conn.reconnect()
            assert conn.link.saw_ready and conn.link.counters.reconnects == 1
            assert not conn.read_state()[0].homed  # an Uno resets when its port opens


def test_board_without_reset_on_open(emulator: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    waits: list[float] = []
    wait_ready = BoardLink.wait_ready

    def counting_wait_ready(link: BoardLink, deadline: float) -> bool:
        waits.append(deadline)
        return wait_ready(link, deadline)

    monkeypatch.setattr(BoardLink, "wait_ready", counting_wait_ready)
    with EmulatedBoard("A0", reset_on_open=False, executable=emulator) as board:
        entry = board_entry("A0", board.url, [0])
        entry["resets_on_open"] = False
        config = hardware_config([entry])
        time.sleep(0.3)  # the board has booted (and printed READY to nobody)
        conn = BoardConnection(config.boards[0], timeouts=config.timeouts)
        with conn:
            assert not conn.link.saw_ready
            assert conn.identify().board_id == "A0"
        assert waits == []  # a board that does not reset is not waited for
        # Expecting a reset that does not come costs ready_s, then ID finds the board.
        entry["resets_on_open"] = True
        config = hardware_config([entry], timeouts={"ready_s": 0.3, "reply_s": 0.2})
        with BoardConnection(config.boards[0], timeouts=config.timeouts) as conn:
            assert not conn.link.saw_ready
            assert conn.identity is not None and conn.identity.board_id == "A0"
