"""Decode rate of NatNet frames (pure Python ``struct``, one core).

Measures ``decode_packet`` on

- the 518 real NatNet 3.0 frames of ``tests/data/natnet-motive-2.1/traffic.pcapng`` (Motive
  2.1: one rigid body, 5 unlabeled and 6 labeled markers per frame), and
- synthetic NatNet 4.1 frames with 1, 10 and 100 rigid bodies (nothing else in them),

and prints frames per second and microseconds per frame (the best of ``--repeats`` runs of
about ``--seconds`` each), plus the encode rate of the synthetic frames. Usage::

    python benchmarks/natnet_decode.py [--seconds 1.0] [--repeats 3]
"""

from __future__ import annotations

import argparse
import math
import platform
import time
from collections.abc import Callable
from pathlib import Path

from mantagrid.mocap.natnet.pcap import read_udp
from mantagrid.mocap.natnet.protocol import (
    FrameOfData,
    MessageId,
    RigidBodyPose,
    Version,
    decode_packet,
    encode_packet,
)

CAPTURE = Path(__file__).resolve().parents[1] / "tests/data/natnet-motive-2.1/traffic.pcapng"


def rate(work: Callable[[], int], seconds: float, repeats: int) -> float:
    """Best items per second of ``work`` (which returns how many items it did)."""
    best = 0.0
    for _ in range(repeats):
        done = 0
        start = time.perf_counter()
        while True:
            done += work()
            elapsed = time.perf_counter() - start
            if elapsed >= seconds:
                break
        best = max(best, done / elapsed)
    return best


def synthetic_frame(n_bodies: int) -> FrameOfData:
    bodies = tuple(
        RigidBodyPose(
            i + 1,
            (0.5 * math.cos(i), 0.75, 0.5 * math.sin(i)),
            (0.0, math.sin(i / 2), 0.0, math.cos(i / 2)),
            True,
            0.0002,
        )
        for i in range(n_bodies)
    )
    return FrameOfData(
        frame_number=1000,
        timestamp_s=12.5,
        rigid_bodies=bodies,
        camera_mid_exposure_ticks=1,
        camera_data_received_ticks=2,
        transmit_ticks=3,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    print(f"Python {platform.python_version()} on {platform.machine()}, one thread")
    real = [d.payload for d in read_udp(CAPTURE) if d.payload[0] == MessageId.FRAMEOFDATA]
    v30 = Version(3, 0)

    def decode_real() -> int:
        for packet in real:
            decode_packet(packet, v30)
        return len(real)

    fps = rate(decode_real, args.seconds, args.repeats)
    size = sum(map(len, real)) / len(real)
    print(
        f"real Motive 2.1 capture (NatNet 3.0, {len(real)} frames, {size:.0f} B each): "
        f"{fps:,.0f} frames/s decoded ({1e6 / fps:.1f} us/frame)"
    )

    v41 = Version(4, 1)
    for n in (1, 10, 100):
        frame = synthetic_frame(n)
        packet = encode_packet(frame, v41)
        batch = max(1, 2000 // n)

        def decode_batch(packet: bytes = packet, batch: int = batch) -> int:
            for _ in range(batch):
                decode_packet(packet, v41)
            return batch

        def encode_batch(frame: FrameOfData = frame, batch: int = batch) -> int:
            for _ in range(batch):
                encode_packet(frame, v41)
            return batch

        fps = rate(decode_batch, args.seconds, args.repeats)
        eps = rate(encode_batch, args.seconds, args.repeats)
        print(
            f"synthetic NatNet 4.1, {n:3d} rigid bodies ({len(packet):5d} B): "
            f"{fps:,.0f} frames/s decoded ({1e6 / fps:.1f} us/frame), "
            f"{eps:,.0f} frames/s encoded"
        )


if __name__ == "__main__":
    main()
