"""Firmware in the loop: build and run the board emulator (the real firmware on the host).

The firmware's sources ship inside the package (``mantagrid/firmware``, package data: the
sketch, its plain C++ sources and the host shim), so they are found the same way from a
checkout and from an installed wheel: :func:`firmware_dir` asks :mod:`importlib.resources`.
This module is the one place that knows how the host programs are built (the sources and
:data:`CXX_FLAGS`); humans run it too::

    python -m mantagrid.testing.firmware build          # the emulator; prints its path
    python -m mantagrid.testing.firmware build --target tests
    python -m mantagrid.testing.firmware test           # build and run the C++ unit tests
    python -m mantagrid.testing.firmware path           # where the firmware sources are

:func:`build_target` compiles the emulator or the unit tests with the host C++ compiler
into a cache folder, once per change of the sources, compiler or flags.
:class:`EmulatedBoard` runs one emulator process, which serves the board's serial line on
a pseudo-terminal (a path pyserial opens like a device) or on a TCP port
(``socket://127.0.0.1:<port>``)::

    with EmulatedBoard("A3", axes=1) as board:
        bus = ActuatorBus(config_with_port(board.url))   # any pyserial-openable URL
        ...
        board.kill()        # the board "disappears" mid-test: BoardDisconnectedError

Environment: ``MANTAGRID_FIRMWARE_DIR`` (another ``firmware`` folder to build, for instance
a modified copy), ``MANTAGRID_EMULATOR_BUILD_DIR`` (the cache folder; default
``$XDG_CACHE_HOME/mantagrid/firmware-emulator``, else ``~/.cache/...``), ``CXX`` (the
compiler). POSIX only (pseudo-terminals, ``fork``/``exec``).
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.resources
import os
import selectors
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import IO, Literal

from mantagrid.errors import HardwareError

EMULATOR_NAME = "mantagrid-emulator"
TESTS_NAME = "mantagrid-firmware-tests"
CXX_FLAGS = ("-std=c++17", "-O2", "-Wall", "-Wextra")
"""The flags of every host build (the emulator and the firmware unit tests)."""

Target = Literal["emulator", "tests"]


@dataclass(frozen=True)
class BuildResult:
    """A compiled host program."""

    executable: Path
    warnings: str
    """What the compiler printed (empty for a warning-free build)."""
    cached: bool
    """True if the sources were unchanged and the earlier build was reused."""


def firmware_dir() -> Path:
    """The firmware sources: ``$MANTAGRID_FIRMWARE_DIR``, else the package's own copy."""
    env = os.environ.get("MANTAGRID_FIRMWARE_DIR")
    if env:
        path = Path(env)
        where = "MANTAGRID_FIRMWARE_DIR"
    else:
        packaged = importlib.resources.files("mantagrid") / "firmware"
        if not isinstance(packaged, Path):  # a zipped install: no folder to compile from
            raise HardwareError(
                f"the firmware sources are inside {packaged} and not in a folder; install "
                "mantagrid unzipped or set MANTAGRID_FIRMWARE_DIR to a firmware folder"
            )
        path = packaged
        where = "the installed mantagrid package"
    if not (path / "src" / "board.cpp").is_file():
        raise HardwareError(
            f"firmware sources not found in {path} (from {where}): expected src/board.cpp "
            "there; set MANTAGRID_FIRMWARE_DIR to a mantagrid firmware folder"
        )
    return path


def default_build_dir() -> Path:
    """``$MANTAGRID_EMULATOR_BUILD_DIR``, else ``mantagrid/firmware-emulator`` in the user cache.

    Builds are kept per hash of their inputs, so one cache serves every checkout.
    """
    env = os.environ.get("MANTAGRID_EMULATOR_BUILD_DIR")
    if env:
        return Path(env)
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return cache / "mantagrid" / "firmware-emulator"


def find_compiler(compiler: str | None = None) -> str:
    """The C++ compiler: ``compiler``, ``$CXX``, or the first of g++, c++, clang++ on PATH."""
    candidates = [compiler] if compiler else []
    if os.environ.get("CXX"):
        candidates.append(os.environ["CXX"])
    candidates += ["g++", "c++", "clang++"]
    for candidate in candidates:
        found = shutil.which(candidate) if candidate else None
        if found:
            return found
    raise HardwareError(
        "no C++ compiler found (tried $CXX, g++, c++, clang++): the firmware emulator is "
        "built from source; install one, e.g. apt-get install g++"
    )


def _sources(firmware: Path, target: Target) -> tuple[list[Path], Path | None]:
    """(C++ files to compile, the sketch if the target needs it)."""
    src = sorted((firmware / "src").glob("*.cpp"))
    host = firmware / "host"
    if target == "emulator":
        files = [
            *src,
            host / "arduino_shim.cpp",
            host / "sim_motor.cpp",
            host / "emulator_main.cpp",
        ]
        return files, firmware / "mantagrid_actuator" / "mantagrid_actuator.ino"
    return [*src, host / "sim_motor.cpp", host / "test_firmware.cpp"], None


def _digest(firmware: Path, compiler: str) -> str:
    h = hashlib.sha256()
    files = sorted(
        [
            *(firmware / "src").glob("*.[ch]*"),
            *(firmware / "host").glob("*.[ch]*"),
            firmware / "mantagrid_actuator" / "mantagrid_actuator.ino",
        ]
    )
    for path in files:
        h.update(path.relative_to(firmware).as_posix().encode())
        h.update(path.read_bytes())
    h.update(" ".join(CXX_FLAGS).encode())
    try:
        version = subprocess.run(
            [compiler, "--version"], capture_output=True, text=True, timeout=30, check=False
        ).stdout
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise HardwareError(f"cannot run the C++ compiler {compiler}: {exc}") from exc
    h.update(compiler.encode() + version.encode())
    return h.hexdigest()[:16]


def build_target(
    target: Target = "emulator",
    *,
    firmware: Path | None = None,
    build_dir: Path | None = None,
    compiler: str | None = None,
    timeout_s: float = 300.0,
) -> BuildResult:
    """Compile the emulator or the firmware unit tests (cached by a hash of the inputs)."""
    firmware = firmware or firmware_dir()
    cxx = find_compiler(compiler)
    folder = (build_dir or default_build_dir()) / _digest(firmware, cxx)
    name = EMULATOR_NAME if target == "emulator" else TESTS_NAME
    executable = folder / name
    log = folder / f"{name}.log"
    if executable.is_file() and os.access(executable, os.X_OK):
        warnings = log.read_text() if log.is_file() else ""
        return BuildResult(executable=executable, warnings=warnings, cached=True)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise HardwareError(
            f"cannot create the emulator build folder {folder} ({exc.strerror}); set "
            "MANTAGRID_EMULATOR_BUILD_DIR to a writable folder"
        ) from None
    files, sketch = _sources(firmware, target)
    partial = folder / f".{name}.{os.getpid()}.tmp"
    command = [
        cxx,
        *CXX_FLAGS,
        f"-I{firmware / 'src'}",
        f"-I{firmware / 'host'}",
        f"-I{firmware}",
        "-o",
        str(partial),
        *map(str, files),
    ]
    if sketch is not None:
        command += ["-x", "c++", str(sketch), "-x", "none"]
    try:
        done = subprocess.run(
            command, capture_output=True, text=True, timeout=timeout_s, check=False
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise HardwareError(f"building the firmware {target} failed: {exc}") from exc
    output = (done.stdout + done.stderr).strip()
    if done.returncode != 0:
        partial.unlink(missing_ok=True)
        raise HardwareError(f"building the firmware {target} failed:\n{output[-4000:]}")
    log.write_text(output)
    os.replace(partial, executable)  # atomic: a parallel build of the same inputs is harmless
    return BuildResult(executable=executable, warnings=output, cached=False)


def build_emulator(
    *, firmware: Path | None = None, build_dir: Path | None = None, compiler: str | None = None
) -> Path:
    """Build (or reuse) the emulator executable and return its path."""
    return build_target(
        "emulator", firmware=firmware, build_dir=build_dir, compiler=compiler
    ).executable


class EmulatedBoard:
    """One emulator process serving one board's serial line (a context manager).

    ``stall``: axis -> hardware height (m) above which upward steps are lost (``None``: all
    upward steps, from the start). ``lost_encoder``: axis -> seconds after start when its
    AS5600 stops answering. ``start_m``: axis -> carriage start height above the bottom stop.
    ``tcp_port``: the port to serve on with ``transport="tcp"`` (0: any free one); give the
    port of a board that was killed to plug it back in at the same URL.
    """

    def __init__(
        self,
        board_id: str = "A0",
        axes: int = 1,
        *,
        transport: Literal["pty", "tcp"] = "pty",
        tcp_port: int = 0,
        watchdog_ms: int | None = None,
        boot_ms: int = 100,
        reset_on_open: bool = True,
        baud_limit: bool = True,
        stall: Mapping[int, float | None] | None = None,
        lost_encoder: Mapping[int, float] | None = None,
        start_m: Mapping[int, float] | None = None,
        noise_counts: int = 1,
        seed: int = 1,
        executable: Path | None = None,
        startup_timeout_s: float = 10.0,
        extra_args: Sequence[str] = (),
    ) -> None:
        if transport not in ("pty", "tcp"):
            raise HardwareError(f"transport must be 'pty' or 'tcp', got {transport!r}")
        self.board_id = board_id
        self.axes = axes
        self.transport = transport
        self.startup_timeout_s = startup_timeout_s
        self._executable = executable
        args = ["--id", board_id, "--axes", str(axes), "--boot-ms", str(boot_ms)]
        if not 0 <= tcp_port <= 65535:
            raise HardwareError(f"tcp_port must be 0 to 65535, got {tcp_port!r}")
        args += ["--tcp", str(tcp_port)] if transport == "tcp" else ["--pty"]
        args += ["--noise", str(noise_counts), "--seed", str(seed)]
        if watchdog_ms is not None:
            args += ["--watchdog-ms", str(watchdog_ms)]
        if not reset_on_open:
            args.append("--no-reset-on-open")
        if not baud_limit:
            args.append("--no-baud-limit")
        for axis, height in (stall or {}).items():
            args += ["--stall", str(axis) if height is None else f"{axis}:{height * 1e6:.0f}"]
        for axis, after_s in (lost_encoder or {}).items():
            args += ["--lost-encoder", f"{axis}:{after_s * 1e3:.0f}"]
        for axis, height in (start_m or {}).items():
            args += ["--start-um", f"{axis}:{height * 1e6:.0f}"]
        self._args = [*args, *extra_args]
        self._process: subprocess.Popen[bytes] | None = None
        self._stderr: IO[bytes] | None = None
        self._url: str | None = None

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> EmulatedBoard:
        """Start the process and wait for its ``PTY``/``TCP`` line."""
        if self._process is not None:
            raise HardwareError(f"emulated board {self.board_id} is already running")
        executable = self._executable or build_emulator()
        self._stderr = tempfile.TemporaryFile()  # noqa: SIM115 - lives as long as the process
        self._process = subprocess.Popen(
            [str(executable), *self._args],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
        )
        try:
            self._url = self._read_endpoint()
        except BaseException:
            self.close()
            raise
        return self

    def _read_endpoint(self) -> str:
        assert self._process is not None and self._process.stdout is not None
        stdout = self._process.stdout
        deadline = time.monotonic() + self.startup_timeout_s
        line = b""
        with selectors.DefaultSelector() as selector:
            selector.register(stdout, selectors.EVENT_READ)
            while not line.endswith(b"\n"):
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise HardwareError(
                        f"emulated board {self.board_id} did not start within "
                        f"{self.startup_timeout_s:g} s{self._stderr_tail()}"
                    )
                if not selector.select(remaining):
                    continue
                chunk = os.read(stdout.fileno(), 1)
                if not chunk:
                    self._process.wait(timeout=5)
                    raise HardwareError(
                        f"emulated board {self.board_id} exited with code "
                        f"{self._process.returncode} before serving{self._stderr_tail()}"
                    )
                line += chunk
        kind, _, value = line.decode(errors="replace").strip().partition(" ")
        if kind == "PTY" and value:
            return value
        if kind == "TCP" and value.isdigit():
            return f"socket://127.0.0.1:{value}"
        raise HardwareError(f"emulated board {self.board_id} printed {line!r}, not PTY/TCP")

    def _stderr_tail(self) -> str:
        if self._stderr is None:
            return ""
        try:
            self._stderr.seek(0)
            text = self._stderr.read().decode(errors="replace").strip()
        except (OSError, ValueError):
            return ""
        return f": {text[-2000:]}" if text else ""

    @property
    def url(self) -> str:
        """What ``serial.serial_for_url`` opens: a pty path or ``socket://127.0.0.1:<port>``."""
        if self._url is None:
            raise HardwareError(f"emulated board {self.board_id} is not started")
        return self._url

    @property
    def pid(self) -> int | None:
        return self._process.pid if self._process is not None else None

    @property
    def running(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def kill(self) -> None:
        """Kill the process at once (the board vanishes, as when its USB cable is pulled)."""
        if self._process is not None and self._process.poll() is None:
            self._process.kill()
            self._process.wait(timeout=5)

    def close(self) -> None:
        """Stop the process (SIGTERM, then SIGKILL) and release its pipes."""
        process, self._process = self._process, None
        if process is not None:
            if process.poll() is None:
                process.send_signal(signal.SIGTERM)
                try:
                    process.wait(timeout=2)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait(timeout=5)
            if process.stdout is not None:
                process.stdout.close()
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None

    def __enter__(self) -> EmulatedBoard:
        if self._process is None:
            self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"EmulatedBoard({self.board_id!r}, axes={self.axes}, url={self._url!r})"


# ---------------------------------------------------------------------- command line
def main(argv: Sequence[str] | None = None) -> int:
    """``python -m mantagrid.testing.firmware build|test|path`` (see the module docstring)."""
    parser = argparse.ArgumentParser(
        prog="python -m mantagrid.testing.firmware",
        description="Build the firmware for the host: the board emulator and the C++ unit tests.",
    )
    commands = parser.add_subparsers(dest="command", required=True)
    build = commands.add_parser("build", help="build (or reuse) a host program; print its path")
    build.add_argument("--target", choices=("emulator", "tests"), default="emulator")
    test = commands.add_parser("test", help="build and run the firmware unit tests")
    commands.add_parser("path", help="print the folder of the firmware sources")
    for sub in (build, test):
        sub.add_argument("--build-dir", type=Path, help="cache folder (default: the user cache)")
        sub.add_argument("--cxx", help="the C++ compiler (default: $CXX, g++, c++, clang++)")
    args = parser.parse_args(argv)
    try:
        if args.command == "path":
            print(firmware_dir())
            return 0
        target: Target = "tests" if args.command == "test" else args.target
        result = build_target(target, build_dir=args.build_dir, compiler=args.cxx)
    except HardwareError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if result.warnings:
        print(result.warnings, file=sys.stderr)
    if args.command == "build":
        print(result.executable)
        return 0
    return subprocess.run([str(result.executable)], check=False).returncode


if __name__ == "__main__":
    sys.exit(main())
