"""The multi-object executor's logic on the mock backend, task files, pass locks."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mantagrid.errors import ConfigError, PlanRequestError
from mantagrid.layout import Layout
from mantagrid.objects import get_object, with_name
from mantagrid.platform.mock import MockConfig, MockPlatform
from mantagrid.recording import MemoryRecorder, read_trajectory
from mantagrid.runtime.multi_job import MultiJobOptions, run_multi_job
from mantagrid.runtime.parallel import ObjectTask, StepClock, run_parallel
from mantagrid.runtime.reach import ReachConfig
from mantagrid.runtime.task_file import load_tasks, parse_tasks

LAYOUT = Layout(3, 3)
# a rigid surface with enough drag that passes stop in the next module
DRAGGY = MockConfig(drag_per_s=4.0, static_slope=0.02)


def _two_spheres() -> list[ObjectTask]:
    sphere = get_object("sphere")
    return [
        ObjectTask(with_name(sphere, "a"), LAYOUT.module_center(0), (0.55, 0.45)),
        ObjectTask(with_name(sphere, "b"), LAYOUT.module_center(8), (-0.45, -0.55)),
    ]


def test_two_objects_on_separate_rows_reach_their_targets() -> None:
    with MockPlatform(LAYOUT, DRAGGY) as platform:
        result = run_parallel(platform, _two_spheres(), ReachConfig(timeout_s=30))
    assert result.success
    assert result.plans[0].paths == {"a": [0, 1, 2], "b": [8, 7, 6]}
    assert result.makespan == 2
    assert [result.results[n].modules_visited for n in ("a", "b")] == [[0, 1, 2], [8, 7, 6]]
    # rows 0 and 2 share no actuator: nothing to arbitrate
    assert result.arbitrations == 0


def test_every_step_has_one_writer_per_actuator() -> None:
    """Both objects pass through modules that share actuators; the executor's merged
    commands come from the arbiter, which the hook sees as records of contested actuators."""
    sphere = get_object("sphere")
    tasks = [
        ObjectTask(with_name(sphere, "a"), LAYOUT.module_center(0), LAYOUT.module_center(2)),
        ObjectTask(with_name(sphere, "b"), LAYOUT.module_center(3), LAYOUT.module_center(5)),
    ]
    memory = MemoryRecorder()
    with MockPlatform(LAYOUT, DRAGGY) as platform:
        run_parallel(platform, tasks, ReachConfig(timeout_s=20), recorders=[memory])
    contested: list[int] = []
    for step in memory.steps:
        records = step.arbitrations
        assert len({r.actuator for r in records}) == len(records)  # one record per actuator
        contested.extend(r.actuator for r in records)
        for record in records:
            assert record.winner not in record.losers
            # the command sent is the winner's height
            assert step.commanded[record.actuator] == pytest.approx(record.height)
    assert contested  # rows 0 and 1 share actuators A4..A7: there were contests


def test_pass_locks_are_all_or_nothing() -> None:
    clock = StepClock()
    assert clock.acquire("a", [0, 1, 4])
    assert not clock.acquire("b", [4, 5])
    assert clock.locks == {0: "a", 1: "a", 4: "a"}  # b took nothing
    assert clock.acquire("a", [4])  # re-entrant for the owner
    clock.release("a")
    assert clock.acquire("b", [4, 5])


def test_duplicate_names_are_refused() -> None:
    sphere = get_object("sphere")
    tasks = [ObjectTask(sphere, (0.0, 0.0), (0.1, 0.1)), ObjectTask(sphere, (0.5, 0.5), (0, 0))]
    with MockPlatform(LAYOUT) as platform, pytest.raises(ConfigError, match="unique"):
        run_parallel(platform, tasks)


def test_task_file_names_repeated_objects(tmp_path: Path) -> None:
    path = tmp_path / "tasks.json"
    path.write_text(
        json.dumps(
            [
                {"object": "sphere", "start": [-0.5, 0.5], "target": [0.5, 0.5]},
                {"object": "sphere", "start": [0.5, -0.5], "target": [-0.5, -0.5]},
                {"object": "cube", "start": [0.0, 0.0], "parked": True},
                {"object": "dice", "start": [0.5, 0.0], "target": [-0.5, 0.0], "timeout_s": 120},
            ]
        )
    )
    tasks = load_tasks(path, LAYOUT)
    assert [t.name for t in tasks] == ["sphere", "sphere-2", "cube", "dice"]
    assert tasks[2].parked and tasks[2].target == tasks[2].start
    assert tasks[3].timeout_s == 120.0 and tasks[0].timeout_s is None


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        ([], "non-empty"),
        ([{"object": "sphere", "start": [0, 0]}], r"entry 0 \('sphere'\): target is missing"),
        (
            [{"object": "banana", "start": [0, 0], "target": [0, 0]}],
            r"entry 0 \('banana'\): object: unknown object",
        ),
        ([{"object": "sphere", "start": [5, 0], "target": [0, 0]}], "outside the 3x3"),
        ([{"object": "sphere", "start": [0, 0], "target": [0, 0], "colour": 1}], "unknown key"),
        (
            [{"object": "sphere", "start": [0, 0], "target": [0, 0], "timeout_s": 0}],
            r"entry 0 \('sphere'\): timeout_s",
        ),
        (
            [{"object": "cube", "start": [0, 0], "target": [0.5, 0.5], "parked": True}],
            "parked object starts in M4 but its target is in M2",  # run used to ignore it
        ),
        (
            [
                {"object": "sphere", "name": "x", "start": [0, 0], "target": [0, 0]},
                {"object": "cube", "name": "x", "start": [0.5, 0], "target": [0.5, 0]},
            ],
            "repeat",
        ),
    ],
)
def test_bad_task_files(data: object, needle: str) -> None:
    with pytest.raises(ConfigError, match=needle):
        parse_tasks(data, LAYOUT)


def test_colocated_objects_leave_the_module_to_an_obstacle_or_the_first() -> None:
    from mantagrid.runtime.parallel import colocated

    assert colocated([("a", 1, False), ("b", 2, False)]) == {}
    # a finished or parked object keeps its module; a moving one pushed in is displaced
    assert colocated([("a", 3, False), ("b", 3, True)]) == {"a": "b"}
    # two moving objects: the first keeps it
    assert colocated([("a", 3, False), ("b", 3, False), ("c", None, False)]) == {"b": "a"}
    # two obstacles: one is enough to block the module, the other is left out too
    assert colocated([("a", 0, True), ("b", 0, True), ("c", 0, False)]) == {"b": "a", "c": "a"}


def test_a_parked_target_other_than_the_start_is_refused() -> None:
    """Even in its own module: a parked object does not move (run used to ignore it)."""
    data = [{"object": "cube", "start": [0, 0], "target": [0.1, 0.1], "parked": True}]
    with pytest.raises(PlanRequestError, match=r"parked object starts at \(0, 0\) but its target"):
        parse_tasks(data, LAYOUT)
    same = [{"object": "cube", "start": [0, 0], "target": [0, 0], "parked": True}]
    assert parse_tasks(same, LAYOUT)[0].parked


def test_only_parked_objects_is_a_trivial_run(tmp_path: Path) -> None:
    """They stay where they are; the run folder is complete and its summary says so
    (it used to fail with "run folder has no trajectory parts")."""
    cube = get_object("cube")
    tasks = [ObjectTask(cube, (0.0, 0.0), (0.0, 0.0), parked=True)]
    with MockPlatform(LAYOUT, DRAGGY) as platform:
        options = MultiJobOptions(
            tasks=tasks, config=ReachConfig(), runs_dir=tmp_path, show_progress=False
        )
        result, run_dir = run_multi_job(platform, options)
    assert result.success and result.results == {} and result.makespan == 0
    parked = result.parked["cube"]
    assert (parked.outcome, parked.success, parked.transfers) == ("parked", True, 0)
    assert parked.final_position == pytest.approx((0.0, 0.0), abs=0.01)
    assert parked.modules_visited == [4]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert [(o["object"], o["outcome"]) for o in summary["objects"]] == [("cube", "parked")]
    assert json.loads((run_dir / "metadata.json").read_text())["status"] == "completed"
    assert len(read_trajectory(run_dir)) >= 1
    assert (run_dir / "trajectory.png").is_file()


def test_parked_objects_are_in_the_run_report(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from mantagrid.cli import app

    path = tmp_path / "tasks.json"
    path.write_text(
        json.dumps(
            [
                {"object": "sphere", "start": [-0.25, 0.25], "target": [0.25, 0.25]},
                {"object": "cube", "name": "rock", "start": [-0.25, -0.25], "parked": True},
            ]
        )
    )
    args = ["run", "--backend", "mock", "--tasks", str(path), "--runs-dir", str(tmp_path / "r")]
    result = CliRunner().invoke(app, [*args, "--json"])
    assert result.exit_code == 0, result.output
    rows = {row["object"]: row for row in json.loads(result.stdout)}
    assert rows["sphere"]["outcome"] == "reached"
    rock = rows["rock"]
    assert (rock["outcome"], rock["success"], rock["modules_visited"]) == ("parked", True, [2])
    x, y = rock["final_position"]  # the neighbour's pass may push it within M2
    assert Layout(2, 2).module_of(x, y) == 2
    assert rock["final_error_m"] == pytest.approx(((x + 0.25) ** 2 + (y + 0.25) ** 2) ** 0.5)
    text = CliRunner().invoke(app, args)
    assert text.exit_code == 0, text.output
    assert any(line.startswith("rock") and "parked" in line for line in text.stdout.splitlines())


def test_a_replan_gives_up_only_the_objects_whose_target_is_now_blocked() -> None:
    """An object given up where another's target is blocks that target: at the replan the
    other is given up too (``target_blocked``, naming it), and so is one whose target is
    that object's module in turn; an object whose way is clear is still planned. (The
    planner's refusal used to end every remaining object as ``plan_failed``.)"""
    from mantagrid.platform.base import PlacedObject, Scene
    from mantagrid.runtime.parallel import ParallelSupervisor, _unfinished

    sphere = get_object("sphere")
    tasks = [
        # a sits in M8 bound for M2, b in M5 bound for M8, c in M4 bound for M5
        ObjectTask(with_name(sphere, "a"), LAYOUT.module_center(8), LAYOUT.module_center(2)),
        ObjectTask(with_name(sphere, "b"), LAYOUT.module_center(5), LAYOUT.module_center(8)),
        ObjectTask(with_name(sphere, "c"), LAYOUT.module_center(4), LAYOUT.module_center(5)),
        # d in M0 bound for M6: clear of all of them
        ObjectTask(with_name(sphere, "d"), LAYOUT.module_center(0), LAYOUT.module_center(6)),
    ]
    with MockPlatform(LAYOUT, DRAGGY) as platform:
        observation = platform.reset(Scene(tuple(PlacedObject(t.obj, *t.start) for t in tasks)))
        supervisor = ParallelSupervisor(platform, tasks, ReachConfig(), "same-module", 0, 3)
        supervisor.start(observation, replan=False)  # the first plan: all four can go
        # a is given up where it is (as a lost pass would leave it), then the replan
        supervisor.results["a"] = _unfinished("a", tasks[0], observation, {}, "retries_exhausted")
        programs = supervisor.start(observation, replan=True)
    assert set(programs) == {"d"}
    outcomes = {name: r.outcome for name, r in supervisor.results.items()}
    assert outcomes == {"a": "retries_exhausted", "b": "target_blocked", "c": "target_blocked"}
    blocked = {e.data["object"]: e.data["blocker"] for e in supervisor.events}
    assert blocked == {"b": "a", "c": "b"}
    assert supervisor.plans[-1].paths["d"][-1] == 6


def test_waiting_for_the_others_counts_towards_a_timeout_only_when_asked() -> None:
    """``b`` passes M4 -> M1 at once, then holds M1 while ``a`` goes round it: with the waits
    counted, the 12 s timeout ends both; without them ``b`` finishes its positioning and
    ``a``, which waited for ``b``'s pass, gets its 12 s of its own moving."""
    sphere = get_object("sphere")
    tasks = [
        ObjectTask(with_name(sphere, "a"), LAYOUT.module_center(0), LAYOUT.module_center(2)),
        ObjectTask(with_name(sphere, "b"), LAYOUT.module_center(4), LAYOUT.module_center(1)),
    ]
    outcomes = {}
    for counts in (True, False):
        with MockPlatform(LAYOUT, DRAGGY) as platform:
            config = ReachConfig(timeout_s=12.0, timeout_counts_waiting=counts)
            result = run_parallel(platform, tasks, config)
        assert result.plans[0].paths["b"][:2] == [4, 1]
        outcomes[counts] = result.results
    assert outcomes[True]["b"].outcome == "timeout"
    assert outcomes[True]["a"].time_s == pytest.approx(12.1, abs=0.05)
    assert outcomes[False]["b"].success
    assert outcomes[False]["a"].time_s > 12.5  # its waits did not count


def test_an_object_s_own_timeout_ends_it_and_not_the_others() -> None:
    sphere = get_object("sphere")
    short = ObjectTask(
        with_name(sphere, "short"), LAYOUT.module_center(0), LAYOUT.module_center(2), timeout_s=2.0
    )
    other = ObjectTask(with_name(sphere, "other"), LAYOUT.module_center(6), LAYOUT.module_center(8))
    with MockPlatform(LAYOUT, DRAGGY) as platform:
        result = run_parallel(platform, [short, other], ReachConfig(timeout_s=60.0))
    assert result.results["short"].outcome == "timeout"
    assert result.results["short"].time_s == pytest.approx(2.1, abs=0.05)
    assert result.results["other"].success
    with pytest.raises(ConfigError, match="timeout"):
        ObjectTask(sphere, (0.0, 0.0), (0.5, 0.0), timeout_s=0.0)


class _Deviated:
    """A finished follower that ended where its plan did not say."""

    deviated = True
    transfers, retries, visited = 1, 0, [0, 1]

    def active_time_s(self) -> float:
        return 5.0


def test_each_object_may_cause_at_most_max_replans_replans() -> None:
    from mantagrid.runtime.parallel import ParallelSupervisor
    from mantagrid.runtime.reach_config import ReachResult

    tasks = _two_spheres()
    with MockPlatform(LAYOUT, DRAGGY) as platform:
        supervisor = ParallelSupervisor(platform, tasks, ReachConfig(), "same-module", 0, 1)
    result = ReachResult(
        "a", False, "replans_exhausted", 0.2, (0.0, 0.0), 3.0, [1], 1, 0, 0, (0.0, 0.0), (0.5, 0.5)
    )
    supervisor.programs = {"a": _Deviated()}  # type: ignore[dict-item]
    supervisor.finished("a", result)
    assert supervisor.replan_wanted and "a" not in supervisor.results  # replanned
    assert supervisor.carried["a"][3] == 5.0  # its time so far goes with it
    supervisor.programs = {"a": _Deviated()}  # type: ignore[dict-item]
    supervisor.finished("a", result)  # a second deviation: over its budget of one
    assert supervisor.results["a"].outcome == "replans_exhausted"
    assert supervisor.results["a"].transfers == 2  # its own and the first program's
    assert "b" not in supervisor.results and supervisor.deviations == {"a": 2}
