"""Command round-trip time to emulated actuator boards (the real firmware on the host).

For one and for nine boards (one axis each), over a pseudo-terminal and over
``socket://``, times one control exchange through :class:`ActuatorBus`: ``set_heights`` (a
``TGT`` to every board) followed by ``read_heights`` (an ``ST`` to every board), and prints
the median and 95th percentile in milliseconds. Boards work in parallel (every board is
sent its request before any reply is read), so nine boards should cost little more than
one. By default the emulator paces its serial line at 115200 baud like an Uno (about
0.09 ms per byte); ``--no-baud-limit`` shows the software overhead alone. Usage::

    python benchmarks/serial_roundtrip.py [--iterations 200] [--boards 1,9] [--no-baud-limit]

Needs a C++ compiler (the emulator is built on first use) and pyserial.
"""

from __future__ import annotations

import argparse
import contextlib
import random
import statistics
import time
from typing import Any

from mantagrid.drivers.bus import ActuatorBus
from mantagrid.drivers.config import parse_hardware_config
from mantagrid.testing.firmware import EmulatedBoard, build_emulator


def bench(transport: str, n_boards: int, iterations: int, baud_limit: bool) -> dict[str, float]:
    executable = build_emulator()
    with contextlib.ExitStack() as stack:
        boards = [
            stack.enter_context(
                EmulatedBoard(
                    f"A{i}",
                    transport=transport,  # type: ignore[arg-type]
                    baud_limit=baud_limit,
                    executable=executable,
                )
            )
            for i in range(n_boards)
        ]
        config: dict[str, Any] = {
            "boards": [
                {"id": b.board_id, "port": b.url, "axes": {0: {"actuator": i}}}
                for i, b in enumerate(boards)
            ],
            "timeouts": {"ready_s": 5.0, "reply_s": 0.5, "retries": 0},
        }
        bus = stack.enter_context(ActuatorBus(parse_hardware_config(config)))
        bus.home("zero")
        rng = random.Random(1)
        times = []
        for k in range(iterations + 10):
            heights = {a: rng.uniform(-0.19, -0.17) for a in bus.actuator_ids}
            t0 = time.perf_counter()
            bus.set_heights(heights)
            bus.read_heights()
            if k >= 10:  # warm-up
                times.append((time.perf_counter() - t0) * 1e3)
        timeouts = sum(h.counters["timeouts"] for h in bus.health().values())
    times.sort()
    return {
        "median_ms": statistics.median(times),
        "p95_ms": times[min(len(times) - 1, round(0.95 * (len(times) - 1)))],
        "max_ms": times[-1],
        "timeouts": float(timeouts),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=200)
    parser.add_argument("--boards", default="1,9", help="comma-separated board counts")
    parser.add_argument("--transports", default="pty,tcp")
    parser.add_argument("--no-baud-limit", action="store_true")
    args = parser.parse_args()
    baud_limit = not args.no_baud_limit
    line = "115200 baud" if baud_limit else "no baud limit"
    print(f"set_heights + read_heights round trip, {args.iterations} iterations, {line}")
    print(f"{'transport':>9} {'boards':>6} {'median ms':>10} {'p95 ms':>8} {'max ms':>8} timeouts")
    for transport in args.transports.split(","):
        for n in (int(x) for x in args.boards.split(",")):
            r = bench(transport, n, args.iterations, baud_limit)
            print(
                f"{transport:>9} {n:>6} {r['median_ms']:>10.2f} {r['p95_ms']:>8.2f} "
                f"{r['max_ms']:>8.2f} {int(r['timeouts']):>8}"
            )


if __name__ == "__main__":
    main()
