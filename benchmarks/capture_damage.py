"""Reading damaged captures: what resynchronising past garbage costs (one core).

Times :func:`~mantagrid.mocap.natnet.pcap.parse_capture` on the real Motive capture
(``tests/data/natnet-motive-2.1/traffic.pcapng``) whole, and with ``--garbage-kib`` of
random bytes written into its middle, as pcapng and as a classic pcap (the same packets),
and prints the best of ``--repeats`` runs. Usage::

    python benchmarks/capture_damage.py [--garbage-kib 1024] [--repeats 3]
"""

from __future__ import annotations

import argparse
import platform
import random
import struct
import time
from pathlib import Path

from mantagrid.mocap.natnet.pcap import Capture, parse_capture

CAPTURE = Path(__file__).resolve().parents[1] / "tests/data/natnet-motive-2.1/traffic.pcapng"


def as_classic_pcap(pcapng: bytes) -> bytes:
    """The enhanced packet blocks of a little-endian, microsecond pcapng as a classic pcap."""
    out = bytearray(struct.pack("<IHHiIII", 0xA1B2C3D4, 2, 4, 0, 0, 65535, 1))
    offset = 0
    while offset < len(pcapng):
        block_type, length = struct.unpack_from("<II", pcapng, offset)
        if block_type == 6:
            high, low, captured, original = struct.unpack_from("<IIII", pcapng, offset + 12)
            ticks = (high << 32) | low
            out += struct.pack("<IIII", ticks // 1_000_000, ticks % 1_000_000, captured, original)
            out += pcapng[offset + 28 : offset + 28 + captured]
        offset += length
    return bytes(out)


def best_of(data: bytes, repeats: int) -> tuple[float, Capture]:
    best = float("inf")
    capture = parse_capture(data)
    for _ in range(repeats):
        start = time.perf_counter()
        capture = parse_capture(data)
        best = min(best, time.perf_counter() - start)
    return best, capture


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--garbage-kib", type=int, default=1024)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    print(f"Python {platform.python_version()} on {platform.machine()}, one thread")
    garbage = random.Random(0).randbytes(args.garbage_kib * 1024)
    pcapng = CAPTURE.read_bytes()
    for name, data in (("pcapng", pcapng), ("pcap", as_classic_pcap(pcapng))):
        middle = len(data) // 2
        for label, bytes_ in (
            ("whole", data),
            (
                f"{args.garbage_kib} KiB of garbage in the middle",
                data[:middle] + garbage + data[middle:],
            ),
        ):
            seconds, capture = best_of(bytes_, args.repeats)
            lost = sum(d.length for d in capture.damage)
            print(
                f"{name:6s} {label}: {seconds * 1e3:7.1f} ms, {len(capture.datagrams)} "
                f"datagrams, {len(capture.damage)} damaged stretch(es), {lost} bytes skipped"
            )


if __name__ == "__main__":
    main()
