"""The reproduction's report: every claim in report.md and report.html, the summary line
counted right, the figures embedded, and nothing in the HTML that needs the network."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from mantagrid.reproduce.claims import ClaimResult, claims, judge_all
from mantagrid.reproduce.plan import RunSettings, plan
from mantagrid.reproduce.report import summary_line, write_report
from mantagrid.reproduce.rules import FAILS, HOLDS, NOT_MEASURED, Judgement

PNG = bytes.fromhex(
    "89504e470d0a1a0a0000000d4948445200000001000000010806000000"
    "1f15c4890000000d4944415478da63f8cfc0f01f0005000201a5d3a3a10000000049454e44ae426082"
)
"""A 1x1 PNG."""


def results() -> list[ClaimResult]:
    """Every claim, with verdicts cycling holds / does not hold / not measured."""
    verdicts = (HOLDS, FAILS, NOT_MEASURED)
    return [
        ClaimResult(c, Judgement(verdicts[k % 3], f"our value {k}"), f"cmd-{c.part}")
        for k, c in enumerate(claims())
    ]


def test_the_summary_line_counts_the_verdicts() -> None:
    chosen = results()[:5]  # holds, fails, not measured, holds, fails
    assert summary_line(chosen) == "2 of 5 claims hold (1 not measured)"
    assert summary_line([]) == "0 of 0 claims hold (0 not measured)"


@pytest.fixture
def report(tmp_path: Path) -> tuple[str, str, list[ClaimResult]]:
    settings = RunSettings(out_dir=tmp_path / "out", quick=True, jobs=2)
    (tmp_path / "out" / "passing-timed").mkdir(parents=True)
    (tmp_path / "out" / "passing-timed" / "passing.png").write_bytes(PNG)
    chosen = results()
    files = write_report(chosen, plan(settings), settings)
    return files.markdown.read_text(), files.html.read_text(), chosen


def test_every_claim_is_in_both_reports_with_its_verdict(
    report: tuple[str, str, list[ClaimResult]],
) -> None:
    md, page, chosen = report
    n = len(chosen)
    holds = sum(r.judgement.verdict == HOLDS for r in chosen)
    unmeasured = sum(r.judgement.verdict == NOT_MEASURED for r in chosen)
    line = f"{holds} of {n} claims hold ({unmeasured} not measured)"
    assert md.splitlines()[2] == f"**{line}**"  # the summary at the top
    assert line in page.split("<table>")[0]
    for r in chosen:
        assert f"### {r.claim.id}\n" in md
        assert f'<h3 id="{r.claim.id}">' in page
        ours = (
            "ours (our method, not the paper's): " if r.claim.ours_rule else ""
        ) + r.judgement.ours
        assert f"- ours: {ours}\n" in md and f"- made by: `{r.command}`" in md
    assert md.count("- verdict: **holds**") == holds
    assert md.count("- verdict: **not measured (quick)**") == 0  # judged by hand: no note
    assert page.count('verdict: <b class="holds">') == holds


def test_the_html_needs_nothing_from_the_network(
    report: tuple[str, str, list[ClaimResult]],
) -> None:
    _, page, _ = report
    assert "<script" not in page.lower()
    assert not re.search(r"(https?:)?//[a-z0-9.-]+\.[a-z]{2,}", page, re.IGNORECASE)
    assert not re.search(r'(src|href)="(?!data:|#)', page)  # only data URIs and anchors
    # the figure that exists is embedded (once), the others are not referenced
    assert page.count('src="data:image/png;base64,') == 1


def test_the_markdown_links_the_figures_that_exist(
    report: tuple[str, str, list[ClaimResult]],
) -> None:
    md, _, _ = report
    assert "![passing.png](passing-timed/passing.png)" in md
    assert "directional-timed/directional.png" not in md  # no such file: no broken link


def test_judged_without_rows_the_report_says_not_measured(tmp_path: Path) -> None:
    settings = RunSettings(out_dir=tmp_path, quick=True)
    files = write_report(judge_all({}, quick=True), plan(settings), settings)
    n = len(claims())
    assert f"0 of {n} claims hold ({n} not measured)" in files.markdown.read_text()
