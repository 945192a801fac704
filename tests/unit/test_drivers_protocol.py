"""Frame encoding and parsing of the actuator-board protocol (pure Python, no port)."""

from __future__ import annotations

import contextlib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mantagrid.drivers.protocol import (
    MAX_SEQ,
    AxisFlag,
    ReadyLine,
    Reply,
    crc8,
    encode_line,
    encode_request,
    flag_names,
    metres_to_um,
    next_seq,
    parse_counters,
    parse_identity,
    parse_line,
    parse_request,
    parse_state,
    split_frame,
    um_to_metres,
)
from mantagrid.errors import FrameChecksumError, SerialProtocolError


def test_crc8_check_value() -> None:
    assert crc8(b"123456789") == 0xF4  # the CRC-8/SMBUS check value
    assert crc8(b"") == 0


def test_encode_request_layout() -> None:
    frame = encode_request(7, "TGT", 0, 150000)
    assert frame.startswith(b"7 TGT 0 150000 *")
    assert frame.endswith(b"\n")
    assert int(frame[-3:-1], 16) == crc8(b"7 TGT 0 150000 ")


@pytest.mark.parametrize(
    ("seq", "command", "args"),
    [
        (0, "ID", ()),
        (MAX_SEQ, "ST", ()),
        (12, "TGT", ("0", "5000", "2", "-3")),
        (3, "WDT", ("500",)),
    ],
)
def test_request_round_trip(seq: int, command: str, args: tuple[str, ...]) -> None:
    request = parse_request(encode_request(seq, command, *args))
    assert (request.seq, request.command, request.args) == (seq, command, args)


def test_reply_round_trips() -> None:
    ok = parse_line(encode_line("5 OK ST 0 150000 151000 -20 A0"))
    assert ok == Reply(seq=5, ok=True, command="ST", fields=("0", "150000", "151000", "-20", "A0"))
    (axis,) = parse_state(ok)
    assert (axis.position_um, axis.target_um, axis.velocity_um_s) == (150000, 151000, -20)
    assert axis.flags == AxisFlag.NOT_HOMED | AxisFlag.MOVING
    assert flag_names(axis.flags) == ("NOT_HOMED", "MOVING")

    err = parse_line(encode_line("6 ERR LIMIT 0"))
    assert isinstance(err, Reply)
    assert (err.ok, err.code, err.error_axis) == (False, "LIMIT", 0)

    anonymous = parse_line(encode_line("- ERR MALFORMED"))
    assert isinstance(anonymous, Reply)
    assert anonymous.seq is None and anonymous.error_axis is None

    ready = parse_line(encode_line("READY id=A3 fw=1.0.0 axes=2"))
    assert ready == ReadyLine(board_id="A3", firmware="1.0.0", axes=2)

    identity = parse_identity(Reply(seq=1, ok=True, command="ID", fields=("A3", "1.0.0", "2")))
    assert (identity.board_id, identity.firmware_major, identity.axes) == ("A3", 1, 2)

    counters = parse_counters(Reply(seq=1, ok=True, command="ERRS", fields=("cks=2", "wdt=0")))
    assert counters == {"cks": 2, "wdt": 0}


def test_firmware_reply_bytes_parse() -> None:
    # A line exactly as the firmware prints it (captured from the emulator).
    assert parse_line(b"0 OK ID A0 1.0.0 1 *D4\n") == Reply(
        seq=0, ok=True, command="ID", fields=("A0", "1.0.0", "1")
    )
    assert isinstance(parse_line(b"READY id=A0 fw=1.0.0 axes=1 *47\r\n"), ReadyLine)


def test_lower_case_checksum_accepted() -> None:
    for n in range(20):  # some of these checksums have hex letters
        line = encode_line(f"{n} OK TGT")
        lowered = line[:-3] + line[-3:-1].lower() + b"\n"
        assert parse_line(lowered) == parse_line(line)


@pytest.mark.parametrize(
    "line",
    [
        b"",
        b"\n",
        b"1 OK ID\n",  # no checksum
        b"1 OK ID *G1\n",  # not hex
        b"1 OK ID *1\n",  # one digit
        b"1 OK ID *123\n",  # three digits
        b"1 OK \x01 *00\n",  # control byte
        b"1 OK \xff *00\n",  # not ASCII
    ],
)
def test_malformed_lines(line: bytes) -> None:
    with pytest.raises(SerialProtocolError):
        parse_line(line)


def test_checksum_mismatch_is_its_own_error() -> None:
    line = bytearray(encode_line("9 OK ST 0 1 2 3 00"))
    line[5] = ord("9")  # one digit changed on the line
    with pytest.raises(FrameChecksumError, match="checksum mismatch"):
        parse_line(bytes(line))


@pytest.mark.parametrize(
    "body",
    [
        "x OK ID",  # bad seq
        "65536 OK ID",  # seq too large
        "-5 OK ID",
        "5 MAYBE ID",  # neither OK nor ERR
        "5 OK",  # no command
        "READY id=A0 fw=1.0.0",  # no axes
        "READY id=A0 fw axes=1",  # not key=value
        "READY id=A0 fw=1 axes=two",
    ],
)
def test_bad_reply_structure(body: str) -> None:
    with pytest.raises(SerialProtocolError):
        parse_line(encode_line(body))


@pytest.mark.parametrize(
    "fields",
    [
        (),
        ("0", "1", "2", "3"),
        ("0", "1", "2", "3", "ZZ"),
        ("0", "1", "2", "x", "00"),
        ("0", "1", "2", "3", "0"),
    ],
)
def test_bad_state_reply(fields: tuple[str, ...]) -> None:
    with pytest.raises(SerialProtocolError):
        parse_state(Reply(seq=1, ok=True, command="ST", fields=fields))


def test_state_parse_wants_an_st_reply() -> None:
    with pytest.raises(SerialProtocolError, match="expected an OK ST"):
        parse_state(Reply(seq=1, ok=False, code="LIMIT"))


@pytest.mark.parametrize(
    ("seq", "command", "args"),
    [
        (-1, "ID", ()),
        (MAX_SEQ + 1, "ID", ()),
        (1, "", ()),
        (1, "T G", ()),
        (1, "TGT", ("a*b",)),
        (1, "TGT", (1.5,)),
        (1, "TGT", (True,)),
        (1, "TGT", tuple(range(9))),
        (1, "TGT", ("9" * 100,)),
    ],
)
def test_encode_refuses_bad_requests(seq: int, command: str, args: tuple[object, ...]) -> None:
    with pytest.raises(SerialProtocolError):
        encode_request(seq, command, *args)  # type: ignore[arg-type]


def test_sequence_numbers_wrap() -> None:
    assert next_seq(0) == 1
    assert next_seq(MAX_SEQ) == 0


def test_units() -> None:
    assert metres_to_um(0.15) == 150000
    assert metres_to_um(-0.0000004) == 0
    assert um_to_metres(150000) == pytest.approx(0.15)
    with pytest.raises(SerialProtocolError):
        metres_to_um(float("nan"))


@settings(max_examples=400, deadline=None)
@given(st.binary(max_size=200))
def test_random_bytes_give_a_frame_or_a_protocol_error(data: bytes) -> None:
    # Anything else than a result or SerialProtocolError propagates and fails the test.
    for parser in (parse_line, parse_request, split_frame):
        with contextlib.suppress(SerialProtocolError):
            parser(data)


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.text(alphabet=st.characters(min_codepoint=0x21, max_codepoint=0x7E), min_size=1),
        min_size=1,
        max_size=10,
    )
)
def test_random_framed_tokens_parse_or_raise(tokens: list[str]) -> None:
    # Well-framed (correct checksum) but arbitrary content: still only frames or errors.
    body = " ".join(tokens)
    try:
        line = encode_line(body)
    except UnicodeEncodeError:  # pragma: no cover - the alphabet is ASCII
        return
    try:
        parsed = parse_line(line)
    except SerialProtocolError:
        return
    assert isinstance(parsed, (Reply, ReadyLine))


@settings(max_examples=200, deadline=None)
@given(
    st.integers(0, MAX_SEQ),
    st.lists(st.integers(-(10**6), 10**6), max_size=8),  # always fits in 96 bytes
)
def test_request_round_trip_property(seq: int, args: list[int]) -> None:
    request = parse_request(encode_request(seq, "TGT", *args))
    assert request.seq == seq
    assert request.args == tuple(str(a) for a in args)
