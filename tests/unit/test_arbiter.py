"""The shared-actuator arbiter: one writer per actuator, priorities, tie rules, records."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mantagrid.control.arbiter import ROLES, ActuatorRequest, arbitrate
from mantagrid.errors import ControlError
from mantagrid.layout import Layout

# the documented priority (the module docstring's rule 1), written here, not read from ROLES
PRIORITY = ("passing", "positioning", "compensation", "hold")
RANK = {role: i for i, role in enumerate(PRIORITY)}  # 0 = highest priority
LAYOUT = Layout(3, 3)


def test_passing_wins_a_shared_edge_over_hold() -> None:
    # M0 passes an object to M1 while M4 (below M1) holds one: A5 is shared by M1 and M4
    layout = Layout(2, 3)
    passing = {a: 0.05 for a in layout.actuators_of(1)}
    hold = {a: 0.0 for a in layout.actuators_of(4)}
    result = arbitrate([("cube", "hold", 4, hold), ("egg", "passing", 1, passing)], layout=layout)
    shared = layout.shared_actuators(1, 4)
    assert shared == (5, 6)
    for a in shared:
        assert result.writers[a] == "egg" and result.heights[a] == 0.05
    for a in (9, 10):
        assert result.writers[a] == "cube" and result.heights[a] == 0.0
    assert [r.actuator for r in result.records] == list(shared)
    record = result.records[0]
    assert (record.winner, record.losers, record.rule) == ("egg", ("cube",), "priority")
    assert record.requested == (("cube", "hold", 0.0), ("egg", "passing", 0.05))
    assert record.to_dict()["winner"] == "egg"


def test_ties_first_module_and_blend() -> None:
    a_req = ActuatorRequest("a", "positioning", 4, {4: 0.02})
    b_req = ActuatorRequest("b", "positioning", 0, {4: 0.04})
    first = arbitrate([a_req, b_req])
    assert first.writers[4] == "a" and first.heights[4] == 0.02
    assert first.records[0].rule == "tie:first" and first.records[0].losers == ("b",)
    by_module = arbitrate([a_req, b_req], tie_break="module")
    assert by_module.writers[4] == "b" and by_module.records[0].rule == "tie:module"
    blend = arbitrate([a_req, b_req, ("c", "hold", 1, {4: 1.0})], mode="blend")
    assert blend.heights[4] == pytest.approx(0.03)
    record = blend.records[0]
    assert (record.rule, record.winner, record.blended, record.losers) == (
        "blend",
        "a",
        ("b",),
        ("c",),
    )


def test_a_writer_with_two_requests_is_named_once() -> None:
    result = arbitrate(
        [
            ("fix", "compensation", 0, {4: 0.01}),
            ("fix", "compensation", 1, {4: 0.03}),
            ("egg", "hold", 3, {4: 0.0}),
        ]
    )
    record = result.records[0]
    assert (record.winner, record.losers, record.rule, record.height) == (
        "fix",
        ("egg",),
        "tie:first",
        0.01,
    )
    blend = arbitrate([("fix", "hold", 0, {4: 0.0}), ("fix", "hold", 1, {4: 0.02})], mode="blend")
    assert blend.records[0].blended == () and blend.heights[4] == pytest.approx(0.01)


def test_uncontested_actuators_have_no_record() -> None:
    result = arbitrate([("a", "hold", 0, {0: 0.0, 1: 0.01})])
    assert result.heights == {0: 0.0, 1: 0.01} and result.records == ()


@pytest.mark.parametrize(
    ("request_", "needle"),
    [
        (("a", "dance", 0, {0: 0.0}), "unknown role 'dance'"),
        (("a", "hold", 0, {0: float("nan")}), "not a finite number"),
        (("a", "hold", 0, {-1: 0.0}), "bad actuator id"),
        (("", "hold", 0, {0: 0.0}), "writer"),
        (("a", "hold", 0, [0.0]), "heights must be a mapping"),
        (("a", "hold"), "expected"),
        (("a", "hold", 0, {9: 0.0}), "A9 are not corners of M0"),
    ],
)
def test_bad_requests(request_: tuple[object, ...], needle: str) -> None:
    with pytest.raises(ControlError, match=needle):
        arbitrate([request_], layout=LAYOUT)  # type: ignore[list-item]


def test_bad_mode() -> None:
    with pytest.raises(ControlError, match="mode"):
        arbitrate([], mode="vote")  # type: ignore[arg-type]
    with pytest.raises(ControlError, match="tie_break"):
        arbitrate([], tie_break="random")  # type: ignore[arg-type]


@st.composite
def request_sets(draw: st.DrawFn) -> list[ActuatorRequest]:
    count = draw(st.integers(0, 12))
    out = []
    for i in range(count):
        module = draw(st.integers(0, LAYOUT.n_modules - 1))
        corners = draw(
            st.lists(st.sampled_from(LAYOUT.actuators_of(module)), min_size=1, unique=True)
        )
        heights = {a: draw(st.floats(-0.2, 0.2)) for a in corners}
        writer = draw(st.sampled_from(["egg", "cube", "puck", "dice"])) + str(i % 3)
        out.append(ActuatorRequest(writer, draw(st.sampled_from(ROLES)), module, heights))
    return out


@settings(max_examples=150, deadline=None, derandomize=True)
@given(requests=request_sets(), blend=st.booleans(), by_module=st.booleans())
def test_one_writer_per_actuator_and_priorities_hold(
    requests: list[ActuatorRequest], blend: bool, by_module: bool
) -> None:
    result = arbitrate(
        requests,
        mode="blend" if blend else "priority",
        tie_break="module" if by_module else "first",
        layout=LAYOUT,
    )
    wanted: dict[int, list[tuple[int, ActuatorRequest]]] = {}
    for index, req in enumerate(requests):
        for a in req.heights:
            wanted.setdefault(a, []).append((index, req))
    assert set(result.heights) == set(result.writers) == set(wanted)
    assert list(result.heights) == sorted(result.heights)
    contested = sorted(a for a, reqs in wanted.items() if len(reqs) > 1)
    assert [r.actuator for r in result.records] == contested
    records = {r.actuator: r for r in result.records}
    for a, reqs in wanted.items():
        top = min(RANK[req.role] for _, req in reqs)
        best = [(i, req) for i, req in reqs if RANK[req.role] == top]
        if by_module:
            best.sort(key=lambda e: (e[1].module, e[0]))
        winner = best[0][1]
        assert result.writers[a] == winner.writer
        if blend and len(best) > 1:
            mean = sum(req.heights[a] for _, req in best) / len(best)
            assert result.heights[a] == pytest.approx(mean)
        else:
            assert result.heights[a] == winner.heights[a]
        if a in records:
            record = records[a]
            assert record.winner == winner.writer
            assert record.requested == tuple(
                (req.writer, req.role, req.heights[a]) for _, req in reqs
            )
            named = [record.winner, *record.blended, *record.losers]
            assert len(named) == len(set(named))  # one writer, each name once
            assert set(named) == {req.writer for _, req in reqs}
            if blend:
                assert set(record.blended) == {req.writer for _, req in best} - {winner.writer}
            else:
                assert record.blended == ()
