"""The table of bad inputs: each gives a one-line error, no traceback, and leaves nothing.

Every case runs the ``mantagrid`` app (``typer.testing.CliRunner``) in an empty folder that
holds only the case's files; a :class:`~mantagrid.errors.MantagridError` is turned into
its one line and exit status 2 by the same code as the console entry point
(:func:`mantagrid.cli.error_line`). Each case checks the exit status, a substring of the
error line, that nothing else was printed on stderr, that no other exception escaped (a
traceback) and that the command created nothing (no run folder, no output file).

``docs/bad-input.md`` is this table: every case's row there must be the row the case
produces (``python tests/unit/test_bad_inputs.py`` writes the table into it). Cases are fast: they
fail before a simulation is built, or use the ``mock`` and ``surface`` backends.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from typer.testing import CliRunner

from mantagrid.cli import ERROR_EXIT_CODE, app, error_line
from mantagrid.errors import MantagridError

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "bad-input.md"
RIG = (ROOT / "examples" / "hardware" / "platform-2x2.yaml").read_text(encoding="utf-8")
"""The example platform YAML (valid)."""
START, END = "<!-- cases:start -->", "<!-- cases:end -->"

TASK = {"object": "sphere", "start": [-0.25, 0.25], "target": [0.25, 0.25]}
"""A good task on a 2x2 grid: M0's centre to M1's."""


@dataclass(frozen=True)
class Case:
    """One bad input: the command line, the files it reads, what it must give."""

    id: str
    args: tuple[str, ...]
    needle: str
    """A substring of the one-line error."""
    files: Mapping[str, str | bytes] = field(default_factory=dict)
    """Files created in the (otherwise empty) working folder before the command; a name
    ending in ``/`` is an empty folder."""
    about: str = ""
    """What the files hold, for the docs table."""
    code: int = ERROR_EXIT_CODE


def tasks(*entries: object) -> str:
    return json.dumps(list(entries))


NOT_UTF8 = b"radius: 0.03  # \xe9t\xe9\n"
"""Latin-1 text: not UTF-8 at byte 16."""
DEEP = 100_000
"""Nesting depth of the crafted files."""
DIGITS_401 = "1" + "0" * 400
"""A coordinate too large for a float."""
REACH_MOCK = ("reach", "--backend", "mock", "--target", "0.25,0.25")
CAPTURE = (ROOT / "tests" / "data" / "natnet-motive-2.1" / "traffic.pcapng").read_bytes()
"""Real Motive traffic (see that folder's README)."""
CAPTURE_PCAP_HEADER = bytes.fromhex("d4c3b2a1020004000000000000000000ffff000001000000")
"""A classic pcap global header (little-endian, version 2.4, Ethernet)."""


CASES: tuple[Case, ...] = (
    # ---------------------------------------------------------------- seeds
    Case(
        "seed-reach",
        ("reach", "--backend", "mock", "--target", "0.25,0.25", "--seed", "-1"),
        "--seed: -1 is negative",
    ),
    Case("seed-demo", ("demo", "--seed", "-1"), "--seed: -1 is negative"),
    Case(
        "seed-run",
        ("run", "--backend", "mock", "--tasks", "tasks.json", "--seed", "-1"),
        "--seed: -1 is negative",
        {"tasks.json": tasks(TASK)},
        "a good task",
    ),
    Case(
        "seed-surface-calibrate",
        ("surface", "calibrate", "--quick", "--seed", "-1"),
        "--seed: -1 is negative",
    ),
    # ---------------------------------------------------------------- objects
    Case(
        "object-bigger-than-module-surface",
        (*REACH_MOCK[:2], "surface", *REACH_MOCK[3:], "--object", "sphere:radius=0.5"),
        "object 'sphere' is 1 m across",
    ),
    Case(
        "object-bigger-than-module-fabric",
        (*REACH_MOCK[:2], "fabric", *REACH_MOCK[3:], "--object", "sphere:radius=0.3"),
        "object 'sphere' is 0.6 m across",
    ),
    Case(
        "object-bigger-than-module-model",
        ("model", "--pitch", "0.1", "--object", "box:size=0.08,mass=0.1"),
        "object 'box' is 0.113 m across",
    ),
    Case(
        "object-bigger-than-module-run",
        ("run", "--backend", "mock", "--tasks", "tasks.json"),
        "entry 0 ('sphere:radius=0.35'): object: object 'sphere' is 0.7 m across",
        {"tasks.json": tasks({**TASK, "object": "sphere:radius=0.35"})},
        "a ball 0.7 m across",
    ),
    Case(
        "object-bigger-than-module-plan",
        ("plan", "--tasks", "tasks.json"),
        "entry 0 ('sphere:radius=0.35'): object: object 'sphere' is 0.7 m across",
        {"tasks.json": tasks({**TASK, "object": "sphere:radius=0.35"})},
        "a ball 0.7 m across",
    ),
    Case(
        "object-spec-key-twice",
        (*REACH_MOCK, "--object", "sphere:radius=0.03,radius=0.05"),
        "radius is given twice",
    ),
    Case(
        "object-spec-radius-and-diameter",
        (*REACH_MOCK, "--object", "sphere:radius=0.03,diameter=0.05,mass=0.05"),
        "give radius or diameter, not both",
    ),
    Case(
        "object-spec-height-and-length",
        (*REACH_MOCK, "--object", "cylinder:radius=0.02,height=0.1,length=0.2,mass=0.05"),
        "give height or length, not both",
    ),
    Case(
        "object-spec-rx-and-dx",
        (*REACH_MOCK, "--object", "egg:rx=0.03,dx=0.05"),
        "give rx or dx, not both",
    ),
    Case(
        "overlapping-starts-run",
        ("run", "--backend", "mock", "--tasks", "tasks.json"),
        "objects 'a' and 'b' overlap at their start points",
        {
            "tasks.json": tasks(
                {**TASK, "name": "a"},
                {**TASK, "name": "b", "start": [-0.24, 0.25], "target": [0.25, -0.25]},
            )
        },
        "two balls 1 cm apart",
    ),
    # ---------------------------------------------------------------- hardware config
    Case(
        "hardware-poll-rate-true",
        ("hw", "check", "--config", "rig.yaml"),
        "poll_rate_hz: Input should be a valid number",
        {"rig.yaml": RIG.replace("poll_rate_hz: 20", "poll_rate_hz: true")},
        "the example platform YAML with poll_rate_hz: true",
    ),
    Case(
        "hardware-port-true",
        ("hw", "check", "--config", "rig.yaml"),
        "mocap.data_port: Input should be a valid integer",
        {"rig.yaml": RIG.replace("data_port: 1511", "data_port: yes")},
        "the example platform YAML with data_port: yes",
    ),
    # ---------------------------------------------------------------- output paths
    Case(
        "model-xml-is-a-folder",
        ("model", "--grid", "1x1", "--xml", "out"),
        "--xml out is a folder: give the name of a file to write",
        {"out/": ""},
        "out is a folder",
    ),
    Case(
        "model-xml-under-a-file",
        ("model", "--grid", "1x1", "--xml", "notes.txt/model.xml"),
        "--xml notes.txt/model.xml cannot be written: notes.txt is a file, not a folder",
        {"notes.txt": "x"},
        "notes.txt is a file",
    ),
    Case(
        "experiment-out-is-a-file",
        ("experiment", "passing", "--quick", "--out", "notes.txt"),
        "--out notes.txt is a file: give a folder",
        {"notes.txt": "x"},
        "notes.txt is a file",
    ),
    Case(
        "surface-validate-out-is-a-file",
        ("surface", "validate", "--quick", "--out", "notes.txt"),
        "--out notes.txt is a file: give a folder",
        {"notes.txt": "x"},
        "notes.txt is a file",
    ),
    Case(
        "surface-calibrate-out-is-a-folder",
        ("surface", "calibrate", "--quick", "--out", "out"),
        "--out out is a folder: give the name of a file to write",
        {"out/": ""},
        "out is a folder",
    ),
    Case(
        "surface-calibrate-figure-is-a-folder",
        ("surface", "calibrate", "--quick", "--out", "params.yaml"),
        "--out (its figure) params.png is a folder",
        {"params.png/": ""},
        "params.png is a folder",
    ),
    Case(
        "fabric-calibrate-out-is-a-file",
        ("fabric", "calibrate", "--quick", "--out", "notes.txt"),
        "--out notes.txt is a file: give a folder",
        {"notes.txt": "x"},
        "notes.txt is a file",
    ),
    Case(
        "runs-dir-is-a-file-reach",
        (*REACH_MOCK, "--runs-dir", "notes.txt"),
        "--runs-dir notes.txt is a file: give a folder",
        {"notes.txt": "x"},
        "notes.txt is a file",
    ),
    Case(
        "runs-dir-is-a-file-demo",
        ("demo", "--runs-dir", "notes.txt"),
        "--runs-dir notes.txt is a file: give a folder",
        {"notes.txt": "x"},
        "notes.txt is a file",
    ),
    Case(
        "runs-dir-is-a-file-run",
        ("run", "--backend", "mock", "--tasks", "tasks.json", "--runs-dir", "notes.txt"),
        "--runs-dir notes.txt is a file: give a folder",
        {"notes.txt": "x", "tasks.json": tasks(TASK)},
        "notes.txt is a file",
    ),
    Case(
        "runs-dir-under-a-file",
        (*REACH_MOCK, "--runs-dir", "notes.txt/runs"),
        "--runs-dir notes.txt/runs cannot be written: notes.txt is a file, not a folder",
        {"notes.txt": "x"},
        "notes.txt is a file",
    ),
    # ---------------------------------------------------------------- task files
    Case(
        "parked-target-moved-run",
        ("run", "--backend", "mock", "--tasks", "tasks.json"),
        "parked object starts at (-0.25, 0.25) but its target is (-0.2, 0.2)",
        {"tasks.json": tasks({**TASK, "target": [-0.2, 0.2], "parked": True})},
        "a parked object with a target 7 cm away, in its module",
    ),
    Case(
        "parked-target-moved-plan",
        ("plan", "--tasks", "tasks.json"),
        "parked object starts at (-0.25, 0.25) but its target is (-0.2, 0.2)",
        {"tasks.json": tasks({**TASK, "target": [-0.2, 0.2], "parked": True})},
        "a parked object with a target 7 cm away, in its module",
    ),
    Case(
        "task-name-with-a-space",
        ("plan", "--tasks", "tasks.json"),
        "tasks file tasks.json, entry 0 ('a b'): name: object name 'a b' must be non-empty",
        {"tasks.json": tasks({**TASK, "name": "a b"})},
        'an entry named "a b"',
    ),
    Case(
        "parked-target-elsewhere-run",
        ("run", "--backend", "mock", "--tasks", "tasks.json"),
        "parked object starts in M0 but its target is in M1",
        {"tasks.json": tasks({**TASK, "parked": True})},
        "a parked object with a target in another module",
    ),
    # ---------------------------------------------------------------- existing validation
    Case("grid-zero-rows", ("layout", "--grid", "0x2"), "bad grid: rows=0"),
    Case("grid-no-cols", ("layout", "--grid", "2x"), "bad grid '2x'"),
    Case("grid-too-big", ("layout", "--grid", "99999x1"), "1 to 64 modules"),
    Case("grid-three-sides", ("layout", "--grid", "2x2x2"), "bad grid '2x2x2'"),
    Case("grid-words-demo", ("demo", "--grid", "two"), "bad grid 'two'"),
    Case("grid-1x1-demo", ("demo", "--grid", "1x1"), "the demo needs at least a 2x2 grid"),
    Case("pitch-negative", ("layout", "--pitch", "-1"), "bad pitch -1.0 m"),
    Case("pitch-nan", ("layout", "--pitch", "nan"), "bad pitch nan m"),
    Case(
        "pitch-zero-plan",
        ("plan", "--tasks", "tasks.json", "--pitch", "0"),
        "bad pitch 0.0 m",
        {"tasks.json": tasks(TASK)},
        "a good task",
    ),
    Case("point-nan", ("layout", "--point", "nan,0"), "coordinates must be finite"),
    Case("point-three-numbers", ("layout", "--point", "1,2,3"), "bad point '1,2,3'"),
    Case("start-one-number", (*REACH_MOCK, "--start", "0.1"), "bad point '0.1'"),
    Case("target-outside", (*REACH_MOCK[:-1], "3,3"), "--target: point (3, 3) m is outside"),
    Case("target-infinite", (*REACH_MOCK[:-1], "inf,0"), "coordinates must be finite"),
    Case("target-missing", REACH_MOCK[:-2], "give a target with --target X,Y"),
    Case("object-unknown", (*REACH_MOCK, "--object", "banana"), "unknown object 'banana'"),
    Case("object-spec-empty", (*REACH_MOCK, "--object", "sphere:"), "nothing after ':'"),
    Case("object-spec-no-value", (*REACH_MOCK, "--object", "sphere:radius"), "malformed"),
    Case(
        "object-spec-not-a-number",
        (*REACH_MOCK, "--object", "sphere:radius=abc"),
        "radius: Input should be a valid number",
    ),
    Case(
        "object-spec-nan",
        (*REACH_MOCK, "--object", "sphere:radius=nan,mass=1"),
        "radius: Input should be a finite number",
    ),
    Case("object-spec-no-mass", (*REACH_MOCK, "--object", "box:size=0.04"), "needs mass"),
    Case(
        "object-spec-negative-size",
        (*REACH_MOCK, "--object", "sphere:radius=-1"),
        "size -1.0 m out of range",
    ),
    Case("object-spec-zero-mass", (*REACH_MOCK, "--object", "sphere:mass=0"), "mass 0.0 kg"),
    Case(
        "object-file-missing",
        (*REACH_MOCK, "--object", "ball.yaml"),
        "object file ball.yaml does not exist",
    ),
    Case(
        "object-file-empty",
        (*REACH_MOCK, "--object", "ball.yaml"),
        "object file ball.yaml holds no object",
        {"ball.yaml": ""},
        "ball.yaml is empty",
    ),
    Case(
        "object-file-malformed",
        (*REACH_MOCK, "--object", "ball.yaml"),
        "object file ball.yaml is not valid YAML (line 2, column 2)",
        {"ball.yaml": "a: [1, 2\nb: 3\n"},
        "ball.yaml is not YAML",
    ),
    Case("mode-unknown", (*REACH_MOCK, "--mode", "fast"), "mode: Input should be 'timed'"),
    Case("direction-unknown", (*REACH_MOCK, "--direction", "up"), "direction: Input should"),
    Case("backend-unknown", (*REACH_MOCK[:2], "warp", *REACH_MOCK[3:]), "unknown backend 'warp'"),
    Case("threshold-zero", (*REACH_MOCK, "--threshold", "0"), "threshold_m: Input should be"),
    Case("timeout-nan", (*REACH_MOCK, "--timeout-s", "nan"), "timeout_s: Input should be a finite"),
    Case("video-on-mock", (*REACH_MOCK, "--video"), "--video needs the simulation"),
    Case(
        "config-for-mock",
        (*REACH_MOCK, "--config", "x.yaml"),
        "the mock backend takes no option, not config",
    ),
    Case(
        "hardware-without-config",
        (*REACH_MOCK[:2], "hardware", *REACH_MOCK[3:]),
        "the hardware backend needs --config FILE",
    ),
    Case(
        "surface-params-missing",
        (*REACH_MOCK[:2], "surface", *REACH_MOCK[3:], "--config", "params.yaml"),
        "surface parameter file params.yaml does not exist",
    ),
    Case(
        "fabric-unknown-sheet",
        (*REACH_MOCK[:2], "fabric", *REACH_MOCK[3:], "--fabric", "wrinkly"),
        "unknown fabric 'wrinkly'",
    ),
    Case(
        "tasks-file-missing",
        ("run", "--backend", "mock", "--tasks", "tasks.json"),
        "cannot read tasks file tasks.json",
    ),
    Case(
        "tasks-file-malformed",
        ("plan", "--tasks", "tasks.json"),
        "tasks file tasks.json is not valid JSON",
        {"tasks.json": "[{"},
        "tasks.json is not JSON",
    ),
    Case(
        "tasks-more-objects-than-modules",
        ("plan", "--tasks", "tasks.json"),
        "5 objects but the 2x2 grid has only 4 modules",
        {
            "tasks.json": tasks(
                *({**TASK, "name": f"s{i}", "start": [-0.4 + 0.1 * i, 0.25]} for i in range(5))
            )
        },
        "five objects on a 2x2 grid",
    ),
    Case(
        "policy-unknown",
        ("run", "--backend", "mock", "--tasks", "tasks.json", "--policy", "far"),
        "unknown separation policy 'far'",
        {"tasks.json": tasks(TASK)},
        "a good task",
    ),
    Case("experiment-unknown", ("experiment", "nope"), "unknown experiment 'nope'"),
    Case(
        "experiment-on-mock",
        ("experiment", "passing", "--backend", "mock"),
        "experiments run on the fabric or surface backend, not 'mock'",
    ),
    Case(
        "experiment-no-jobs",
        ("experiment", "passing", "--jobs", "0"),
        "jobs: Input should be greater than or equal to 1",
    ),
    Case(
        "experiment-fabric-config-missing",
        ("experiment", "passing", "--fabric-config", "sheet.yaml"),
        "cannot read fabric config sheet.yaml",
    ),
    Case(
        "experiment-unknown-executor",
        ("experiment", "passing", "--quick", "--executor", "dask"),
        "--executor: local or ray, not 'dask'",
    ),
    Case(
        "experiment-address-without-ray",
        ("experiment", "passing", "--quick", "--address", "auto"),
        "--address is for --executor ray",
    ),
    Case(
        "experiment-ray-bad-address",
        ("experiment", "passing", "--quick", "--executor", "ray", "--address", "ray://head"),
        "--address: give local, auto, HOST:PORT (a running Ray cluster's head) or ray://HOST:PORT",
    ),
    Case(
        "experiment-trial-unknown",
        ("experiment", "passing", "--quick", "--backend", "surface", "--trial", "nope"),
        "passing has no trial 'nope' with these options; trials: surface-2x2-timed-sphere-0",
    ),
    Case(
        "experiment-view-without-trial",
        ("experiment", "passing", "--view"),
        "--view shows one trial: give --trial KEY",
    ),
    Case(
        "experiment-view-bad-speed",
        ("experiment", "passing", "--trial", "x", "--view", "--speed", "10"),
        "--speed: '10' out of range (0.25 to 4, or max)",
    ),
    Case("demo-view-bad-speed", ("demo", "--view", "--speed", "0"), "--speed: '0' out of range"),
    Case(
        "reach-view-bad-port",
        (*REACH_MOCK, "--view", "--port", "70000"),
        "--port: 70000 is not a port number (0 to 65535)",
    ),
    Case("view-bad-speed", ("view", "--speed", "fast-ish"), "--speed: 'fast-ish' is not a number"),
    Case(
        "view-too-many-objects",
        ("view", "--grid", "1x1", "--object", "sphere", "--object", "puck"),
        "2 objects for 1 module(s)",
    ),
    Case(
        "view-unknown-compensation",
        ("view", "--backend", "mock", "--compensation", "wobble"),
        "unknown compensation strategy 'wobble'",
    ),
    Case("view-bad-port", ("view", "--port", "-1"), "--port: -1 is not a port number"),
    Case(
        "replay-missing-folder",
        ("replay", "nowhere"),
        "run folder nowhere does not exist or is not a folder",
    ),
    Case(
        "replay-not-a-run-folder",
        ("replay", "notes/"),
        "notes is not a run folder (no config.yaml and metadata.json",
        {"notes/": ""},
        "an empty folder",
    ),
    Case(
        "reproduce-on-mock",
        ("reproduce", "--quick", "--backend", "mock"),
        "reproduce runs on fabric or surface, not 'mock'",
    ),
    Case(
        "reproduce-unknown-sheet",
        ("reproduce", "--quick", "--fabric", "silk"),
        "the sheet is taut or draped, not 'silk'",
    ),
    Case("reproduce-no-jobs", ("reproduce", "--quick", "--jobs", "0"), "--jobs: give 1 to 256"),
    Case(
        "reproduce-unknown-part",
        ("reproduce", "--quick", "--part", "juggling"),
        "--part juggling: no such part; the parts: passing-timed,",
    ),
    Case(
        "reproduce-fabric-config-missing",
        ("reproduce", "--quick", "--fabric-config", "sheet.yaml"),
        "cannot read fabric config sheet.yaml",
    ),
    Case(
        "reproduce-ray-bad-address",
        ("reproduce", "--quick", "--executor", "ray", "--address", "head:99999"),
        "not 'head:99999'",
    ),
    Case(
        "fabric-calibrate-unknown-executor",
        ("fabric", "calibrate", "--quick", "--executor", "slurm"),
        "--executor: local or ray, not 'slurm'",
    ),
    Case(
        "surface-calibrate-address-without-ray",
        ("surface", "calibrate", "--quick", "--address", "auto"),
        "--address is for --executor ray",
    ),
    Case(
        "surface-calibrate-no-jobs",
        ("surface", "calibrate", "--quick", "--jobs", "0"),
        "--jobs: give 1 to 256 parallel fits, not 0",
    ),
    Case(
        "reproduce-out-is-a-file",
        ("reproduce", "--quick", "--out", "notes.txt"),
        "--out notes.txt is a file: give a folder",
        {"notes.txt": "x"},
        "notes.txt is a file",
    ),
    Case(
        "surface-calibrate-unknown-object",
        ("surface", "calibrate", "--objects", "sphere,banana"),
        "unknown object 'banana'",
    ),
    Case(
        "fabric-calibrate-no-jobs",
        ("fabric", "calibrate", "--jobs", "0"),
        "--jobs and --seeds must be at least 1",
    ),
    Case(
        "hardware-config-missing",
        ("hw", "check", "--config", "rig.yaml"),
        "cannot read platform config rig.yaml",
    ),
    Case(
        "hardware-config-empty",
        ("hw", "check", "--config", "rig.yaml"),
        "rig.yaml: the top level must be a mapping",
        {"rig.yaml": ""},
        "rig.yaml is empty",
    ),
    # ---------------------------------------------------------------- files that are not UTF-8
    Case(
        "utf8-plan-tasks",
        ("plan", "--tasks", "tasks.json"),
        "tasks file tasks.json is not UTF-8 text (byte 0)",
        {"tasks.json": b"\xff\xfe[]"},
        "tasks.json starts with a UTF-16 byte order mark",
    ),
    Case(
        "utf8-run-tasks",
        ("run", "--backend", "mock", "--tasks", "tasks.json"),
        "tasks file tasks.json is not UTF-8 text (byte 0)",
        {"tasks.json": b"\xff\xfe[]"},
        "tasks.json starts with a UTF-16 byte order mark",
    ),
    Case(
        "utf8-object-file",
        (*REACH_MOCK, "--object", "ball.yaml"),
        "object file ball.yaml is not UTF-8 text (byte 16)",
        {"ball.yaml": NOT_UTF8},
        "ball.yaml in Latin-1",
    ),
    Case(
        "utf8-hardware-config",
        ("hw", "check", "--config", "rig.yaml"),
        "platform config rig.yaml is not UTF-8 text (byte 16)",
        {"rig.yaml": NOT_UTF8},
        "rig.yaml in Latin-1",
    ),
    Case(
        "utf8-hardware-backend",
        (*REACH_MOCK[:2], "hardware", *REACH_MOCK[3:], "--config", "rig.yaml"),
        "platform config rig.yaml is not UTF-8 text (byte 16)",
        {"rig.yaml": NOT_UTF8},
        "rig.yaml in Latin-1",
    ),
    Case(
        "utf8-surface-params",
        (*REACH_MOCK[:2], "surface", *REACH_MOCK[3:], "--config", "params.yaml"),
        "surface parameter file params.yaml is not UTF-8 text (byte 16)",
        {"params.yaml": NOT_UTF8},
        "params.yaml in Latin-1",
    ),
    Case(
        "utf8-fabric-config",
        (*REACH_MOCK[:2], "fabric", *REACH_MOCK[3:], "--config", "sheet.yaml"),
        "fabric config sheet.yaml is not UTF-8 text (byte 16)",
        {"sheet.yaml": NOT_UTF8},
        "sheet.yaml in Latin-1",
    ),
    Case(
        "utf8-experiment-fabric-config",
        ("experiment", "passing", "--quick", "--fabric-config", "sheet.yaml"),
        "fabric config sheet.yaml is not UTF-8 text (byte 16)",
        {"sheet.yaml": NOT_UTF8},
        "sheet.yaml in Latin-1",
    ),
    # ---------------------------------------------------------------- crafted files
    Case(
        "json-401-digits-plan",
        ("plan", "--tasks", "tasks.json"),
        "start: must be [x, y] in metres, finite",
        {"tasks.json": f'[{{"object": "sphere", "start": [{DIGITS_401}, 0], "target": [0, 0]}}]'},
        "a coordinate of 401 digits",
    ),
    Case(
        "json-401-digits-run",
        ("run", "--backend", "mock", "--tasks", "tasks.json"),
        "start: must be [x, y] in metres, finite",
        {"tasks.json": f'[{{"object": "sphere", "start": [{DIGITS_401}, 0], "target": [0, 0]}}]'},
        "a coordinate of 401 digits",
    ),
    Case(
        "json-1e400",
        ("plan", "--tasks", "tasks.json"),
        "start: must be [x, y] in metres, finite",
        {"tasks.json": '[{"object": "sphere", "start": [1e400, 0], "target": [0, 0]}]'},
        "a coordinate 1e400",
    ),
    Case(
        "json-5000-digits",
        ("plan", "--tasks", "tasks.json"),
        "tasks file tasks.json is not valid JSON: a number has more than 4300 digits",
        {"tasks.json": "[" + "1" * 5000 + "]"},
        "a number of 5000 digits",
    ),
    Case(
        "json-deep-plan",
        ("plan", "--tasks", "tasks.json"),
        "tasks file tasks.json is nested too deeply",
        {"tasks.json": "[" * DEEP + "]" * DEEP},
        f"lists nested {DEEP} deep",
    ),
    Case(
        "json-deep-run",
        ("run", "--backend", "mock", "--tasks", "tasks.json"),
        "tasks file tasks.json is nested too deeply",
        {"tasks.json": "[" * DEEP + "]" * DEEP},
        f"lists nested {DEEP} deep",
    ),
    Case(
        "yaml-deep-object-file",
        (*REACH_MOCK, "--object", "ball.yaml"),
        "object file ball.yaml is nested too deeply",
        {"ball.yaml": "shape: sphere\nradius: " + "[" * DEEP + "]" * DEEP},
        f"a value nested {DEEP} deep",
    ),
    Case(
        "yaml-deep-hardware-config",
        ("hw", "check", "--config", "rig.yaml"),
        "platform config rig.yaml is nested too deeply",
        {"rig.yaml": "[" * DEEP + "]" * DEEP},
        f"lists nested {DEEP} deep",
    ),
    Case(
        "json-duplicate-key",
        ("plan", "--tasks", "tasks.json"),
        "not valid JSON: key 'start' is given twice",
        {"tasks.json": '[{"object": "sphere", "start": [0, 0], "start": [0.5, 0]}]'},
        "an entry with two starts",
    ),
    Case(
        "yaml-duplicate-key",
        (*REACH_MOCK, "--object", "ball.yaml"),
        "not valid YAML (line 3, column 1): key 'radius' is given twice",
        {"ball.yaml": "shape: sphere\nradius: 0.03\nradius: 0.3\nmass: 0.05\n"},
        "ball.yaml gives radius twice",
    ),
    # ---------------------------------------------------------------- motion capture
    Case(
        "mocap-decode-folder",
        ("mocap", "decode", "captures"),
        "captures: is a directory",
        {"captures/": ""},
        "captures is a folder",
    ),
    Case(
        "mocap-decode-empty",
        ("mocap", "decode", "empty.pcapng"),
        "empty.pcapng: not a capture file: empty",
        {"empty.pcapng": b""},
        "an empty file",
    ),
    Case(
        "mocap-decode-random-bytes",
        ("mocap", "decode", "rand.bin"),
        "rand.bin: not a capture file: neither pcap nor pcapng",
        {"rand.bin": bytes(range(7, 250, 3)) * 4},
        "bytes that are no capture",
    ),
    Case(
        "mocap-decode-header-cut",
        ("mocap", "decode", "cut.pcap"),
        "cut.pcap: pcap header cut short (18 of 24 bytes): nothing to read",
        {"cut.pcap": CAPTURE_PCAP_HEADER[:18]},
        "a pcap file cut inside its header",
    ),
    Case(
        "mocap-decode-wrong-port",
        ("mocap", "decode", "traffic.pcapng", "--port-base", "2000"),
        "no UDP traffic on ports 2000 and 2001 (--port-base 2000); the capture holds UDP ports "
        "1511",
        {"traffic.pcapng": CAPTURE},
        "the real Motive capture, wrong ports",
    ),
    # ---------------------------------------------------------------- dead actuators
    Case(
        "dead-actuator-unknown",
        (*REACH_MOCK, "--dead-actuators", "A4,A99"),
        "actuator A99 does not exist: a 2x2 grid has actuators A0..A8",
    ),
    Case(
        "dead-actuator-not-an-id",
        (*REACH_MOCK, "--dead-actuators", "left"),
        "bad actuator 'left'",
    ),
)


@dataclass(frozen=True)
class Outcome:
    code: int
    stderr: list[str]
    """The non-empty lines of stderr, the error line included."""
    escaped: BaseException | None
    """An exception that is neither an exit nor a MantagridError (a traceback)."""


runner = CliRunner()


def run_case(case: Case, folder: Path) -> Outcome:
    """Run ``case`` in ``folder`` (after writing its files there)."""
    for name, content in case.files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if name.endswith("/"):
            path.mkdir()
        elif isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
    old = Path.cwd()
    os.chdir(folder)
    try:
        result = runner.invoke(app, list(case.args))
    finally:
        os.chdir(old)
    stderr = [line for line in result.stderr.splitlines() if line.strip()]
    exc = result.exception
    if isinstance(exc, MantagridError):
        return Outcome(ERROR_EXIT_CODE, [*stderr, error_line(exc)], None)
    escaped = None if exc is None or isinstance(exc, SystemExit) else exc
    return Outcome(result.exit_code, stderr, escaped)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def describe(case: Case) -> str:
    """The input column: the command line, and the files when there are any."""
    command = f"`mantagrid {' '.join(case.args)}`"
    return _cell(command + (f" ({case.about})" if case.about else ""))


def row(case: Case, outcome: Outcome) -> str:
    """The docs table's row of ``case``."""
    got = outcome.stderr[-1] if outcome.stderr else "(nothing on stderr)"
    return f"| {case.id} | {describe(case)} | {outcome.code} | `{_cell(got)}` |"


def _documented_rows() -> dict[str, str]:
    text = DOC.read_text(encoding="utf-8")
    table = text.split(START, 1)[1].split(END, 1)[0]
    rows = [line.strip() for line in table.splitlines() if line.startswith("| ")]
    return {line.split("|")[1].strip(): line for line in rows[2:]}


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input(case: Case, tmp_path: Path) -> None:
    outcome = run_case(case, tmp_path)
    assert outcome.escaped is None, f"traceback: {outcome.escaped!r}"
    assert outcome.code == case.code, outcome.stderr
    assert len(outcome.stderr) == 1, outcome.stderr
    line = outcome.stderr[0]
    assert line.startswith("error: ") and case.needle in line, line
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted(name.rstrip("/") for name in case.files), f"the command left {left}"
    if _documented_rows().get(case.id) != row(case, outcome):
        pytest.fail(f"docs/bad-input.md: the row of {case.id} is stale; now {row(case, outcome)}")


def test_the_docs_table_has_no_other_cases() -> None:
    assert list(_documented_rows()) == [c.id for c in CASES]


def markdown_rows() -> list[str]:
    """Every case's row (run each in a fresh temporary folder)."""
    import tempfile

    rows = []
    for case in CASES:
        with tempfile.TemporaryDirectory() as folder:
            rows.append(row(case, run_case(case, Path(folder))))
    return rows


def write_doc() -> None:
    """Rewrite the table between the markers of ``docs/bad-input.md``."""
    header = ["| case | input | exit | what it gets |", "| --- | --- | --- | --- |"]
    text = DOC.read_text(encoding="utf-8")
    before, rest = text.split(START, 1)
    after = rest.split(END, 1)[1]
    table = "\n".join([*header, *markdown_rows()])
    DOC.write_text(f"{before}{START}\n{table}\n{END}{after}", encoding="utf-8")
    sys.stdout.write(f"wrote {len(CASES)} cases to {DOC}\n")


if __name__ == "__main__":
    write_doc()
