"""The board link and the board commands against a scripted board, on a fake clock.

No process, no port, no sleeping: the transport answers each request from a script, and a
read that finds nothing advances the fake clock by the transport's poll timeout, as a real
read would block for it. (The real firmware is driven in tests/hardware_emulated.)
"""

from __future__ import annotations

from collections.abc import Callable

import pytest

from mantagrid.drivers.board import BoardConnection, home_boards
from mantagrid.drivers.config import BoardConfig, TimeoutConfig
from mantagrid.drivers.link import POLL_TIMEOUT_S, BoardLink, SerialTransport
from mantagrid.drivers.protocol import Request, encode_line, parse_request
from mantagrid.errors import (
    BoardDisconnectedError,
    BoardError,
    BoardRefusedError,
    SerialProtocolError,
)

TIMEOUTS = TimeoutConfig(ready_s=0.5, reply_s=0.25, retries=2)


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0
        self.slept: list[float] = []

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now += seconds


Script = Callable[[Request], list[bytes]]


def line(body: str) -> bytes:
    return encode_line(body)


class ScriptedBoard:
    """A transport: every request written gets the lines ``script(request)`` returns."""

    def __init__(self, clock: FakeClock, script: Script, boot: list[bytes] | None = None) -> None:
        self.clock = clock
        self.script = script
        self.inbox = bytearray(b"".join(boot or []))
        self.written: list[bytes] = []
        self.timeout: float | None = POLL_TIMEOUT_S

    @property
    def in_waiting(self) -> int:
        return len(self.inbox)

    def read(self, size: int = 1) -> bytes:
        if not self.inbox:
            self.clock.now += POLL_TIMEOUT_S  # a read blocks for its timeout when idle
            return b""
        data = bytes(self.inbox[:size])
        del self.inbox[:size]
        return data

    def write(self, data: bytes, /) -> int:
        self.written.append(data)
        if data.strip():
            for reply in self.script(parse_request(data)):
                self.inbox.extend(reply)
        return len(data)

    def reset_input_buffer(self) -> None:
        self.inbox.clear()

    def close(self) -> None:
        pass


def make_link(script: Script, boot: list[bytes] | None = None) -> tuple[BoardLink, ScriptedBoard]:
    clock = FakeClock()
    board = ScriptedBoard(clock, script, boot)

    def factory(url: str, baud: int, timeout: float) -> SerialTransport:
        return board

    link = BoardLink(
        "A0", "fake://A0", 115200, timeouts=TIMEOUTS, transport_factory=factory, clock=clock
    )
    link.open()
    return link, board


def seqs(board: ScriptedBoard) -> list[int]:
    return [parse_request(frame).seq for frame in board.written]


def ok(request: Request, fields: str = "") -> bytes:
    return line(f"{request.seq} OK {request.command}" + (f" {fields}" if fields else ""))


# ---------------------------------------------------------------------- the link
def test_an_answer_comes_back_with_the_request_s_sequence_number() -> None:
    link, board = make_link(lambda r: [ok(r, "A0 1.0.0 1")])
    first = link.request("ID")
    second = link.request("ID")
    assert (first.ok, first.command, first.fields) == (True, "ID", ("A0", "1.0.0", "1"))
    assert (first.seq, second.seq) == (1, 2) and seqs(board) == [1, 2]
    assert link.counters.requests == 2 and link.counters.replies == 2
    assert link.counters.timeouts == 0 and link.in_flight is None


def test_a_board_that_stays_silent_is_asked_again_then_disconnected() -> None:
    link, board = make_link(lambda r: [])
    started = link.opened_at
    with pytest.raises(
        BoardDisconnectedError, match=r"did not answer ID within 0.25 s \(3 attempts\)"
    ):
        link.request("ID")
    assert seqs(board) == [1, 2, 3]  # each attempt with a new sequence number
    assert link.counters.timeouts == 3 and link.counters.retries == 2
    assert not link.connected and link.last_error is not None
    assert 0.75 <= board.clock.now - started < 0.8  # three reply timeouts, on the fake clock
    with pytest.raises(BoardDisconnectedError, match="not connected"):
        link.request("ID")


def test_a_late_reply_to_an_earlier_attempt_is_dropped_and_counted() -> None:
    def script(request: Request) -> list[bytes]:
        if request.seq == 1:
            return []  # lost: the link times out and sends it again as seq 2
        return [line(f"{request.seq - 1} OK ST"), ok(request, "0 1 2 3 20")]

    link, _ = make_link(script)
    reply = link.request("ST")
    assert reply.seq == 2 and reply.fields == ("0", "1", "2", "3", "20")
    assert link.counters.sequence_errors == 1
    assert link.counters.timeouts == 1 and link.counters.retries == 1


def test_a_request_the_board_got_damaged_is_sent_again() -> None:
    calls: list[int] = []

    def script(request: Request) -> list[bytes]:
        calls.append(request.seq)
        return [line("- ERR CHECKSUM")] if len(calls) == 1 else [ok(request)]

    link, _ = make_link(script)
    assert link.request("EN").ok
    assert calls == [1, 2]
    assert link.counters.damaged_requests == 1 and link.counters.retries == 1


def test_a_request_damaged_every_time_is_a_protocol_error() -> None:
    link, _ = make_link(lambda r: [line(f"{r.seq} ERR MALFORMED")])
    with pytest.raises(SerialProtocolError, match=r"arrived damaged 3 times \(MALFORMED\)"):
        link.request("EN")
    assert link.counters.damaged_requests == 3 and link.connected


def test_a_refusal_names_its_code_its_axis_and_what_to_do() -> None:
    link, _ = make_link(lambda r: [line(f"{r.seq} ERR NOTHOMED 1")])
    with pytest.raises(
        BoardRefusedError, match=r"refused TGT 1 5000: NOTHOMED \(axis 1\); home"
    ) as e:
        link.request("TGT", 1, 5000)
    assert (e.value.code, e.value.axis) == ("NOTHOMED", 1)
    assert link.counters.refused == 1 and link.counters.retries == 0


def test_noise_damaged_replies_and_a_reset_are_counted_and_skipped() -> None:
    def script(request: Request) -> list[bytes]:
        damaged = bytearray(ok(request))
        damaged[0] ^= 0x01
        ready = line("READY id=A0 fw=1.0.0 axes=1")
        return [b"garbage\n", bytes(damaged), ready, ok(request)]

    link, _ = make_link(script)
    assert link.request("ID").ok
    counters = link.counters
    assert (counters.malformed_replies, counters.checksum_errors, counters.resets) == (1, 1, 1)
    assert link.saw_ready and link.last_error == "board A0 reset unexpectedly"


def test_one_request_at_a_time_and_abandon_clears_the_way() -> None:
    link, board = make_link(lambda r: [ok(r)])
    pending = link.submit("ST")
    with pytest.raises(BoardError, match="still in flight"):
        link.submit("STOP")
    assert link.in_flight is pending
    link.abandon()
    assert link.in_flight is None
    assert link.request("STOP").ok
    assert [parse_request(f).command for f in board.written] == ["ST", "STOP"]


# ---------------------------------------------------------------------- the board
AXES_1 = {"id": "A0", "port": "fake://A0", "axes": {0: {"actuator": 0}}}


def fake_board(
    script: Script, *, boot: bool = True, **config: object
) -> tuple[BoardConnection, ScriptedBoard, FakeClock]:
    clock = FakeClock()
    ready = [line("READY id=A0 fw=1.0.0 axes=1")] if boot else []
    board = ScriptedBoard(clock, script, ready)
    conn = BoardConnection(
        BoardConfig.model_validate({**AXES_1, **config}),
        timeouts=TIMEOUTS,
        transport_factory=lambda *_: board,
        clock=clock,
        sleep=clock.sleep,
    )
    return conn, board, clock


def firmware(states: list[str]) -> Script:
    """ID as A0 with one axis; each ST gives the next flags of ``states`` (the last repeats)."""

    def script(request: Request) -> list[bytes]:
        if request.command == "ID":
            return [ok(request, "A0 1.0.0 1")]
        if request.command == "ST":
            flags = states.pop(0) if len(states) > 1 else states[0]
            return [ok(request, f"0 200000 200000 0 {flags}")]
        return [ok(request)]

    return script


def test_opening_waits_for_ready_identifies_and_configures() -> None:
    conn, board, _ = fake_board(firmware(["20"]))
    conn.open()
    assert conn.connected and conn.link.saw_ready and conn.identity is not None
    commands = [parse_request(f).command for f in board.written]
    assert commands == ["ID", "WDT", "CAL", "LIM"]
    lim = parse_request(board.written[-1])
    assert lim.args == ("0", "5000", "395000")  # the default soft limits, micrometres


def test_silent_port_is_disconnected() -> None:
    # (was in tests/hardware_emulated with a transport that slept against wall-clock
    # deadlines; the deadlines are on the injected clock)
    conn, _, clock = fake_board(lambda r: [], boot=False)
    started = clock.now
    with pytest.raises(BoardDisconnectedError, match=r"no READY line within 0\.5 s"):
        conn.open()
    assert not conn.connected
    assert clock.now - started == pytest.approx(0.5 + 3 * 0.25, abs=0.05)  # READY, 3 x ID


def test_wait_homed_polls_on_the_injected_clock() -> None:
    conn, _, clock = fake_board(firmware(["40", "40", "40", "00"]))  # HOMING x3, then homed
    conn.open()
    conn.wait_homed(timeout_s=5.0, poll_s=0.05)
    assert clock.slept == [0.05, 0.05, 0.05]


def test_wait_homed_gives_up_at_its_timeout() -> None:
    conn, _, clock = fake_board(firmware(["40"]))  # homing forever
    conn.open()
    with pytest.raises(BoardError, match=r"homing did not finish within 1 s"):
        conn.wait_homed(timeout_s=1.0, poll_s=0.1)
    assert 9 <= len(clock.slept) <= 11


def test_home_boards_zero_declares_every_axis() -> None:
    conn, board, _ = fake_board(firmware(["00"]))
    conn.open()
    before = len(board.written)
    home_boards([conn], "zero", position_m=0.2)
    (zero,) = [parse_request(f) for f in board.written[before:]]
    assert (zero.command, zero.args) == ("ZERO", ("0", "200000"))


def test_reconnect_counts_and_settles_on_the_injected_sleep() -> None:
    conn, board, clock = fake_board(firmware(["20"]))
    conn.open()
    board.inbox.extend(line("READY id=A0 fw=1.0.0 axes=1"))  # the Uno resets on reopening
    conn.reconnect(settle_s=0.1)
    assert conn.connected and conn.link.counters.reconnects == 1
    assert clock.slept == [0.1]
