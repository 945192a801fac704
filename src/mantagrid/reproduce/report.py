"""The reproduction's report: ``report.md`` and ``report.html`` in the output folder.

One section per claim (the paper's statement and value, ours, holds or not, the figure, the
command that made the rows), grouped by the part that judges it, under a summary line
"K of N claims hold (M not measured)" and the platform, sheet, backend, git SHA and
versions. The HTML is one file readable offline: inline CSS, the figures embedded as data
URIs, no script and no external address. Both depend only on the claims, the code and the
versions (no clock), so a resumed run that ran nothing writes the same report.
"""

from __future__ import annotations

import base64
import html
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from mantagrid.recording.metadata import git_sha, package_version
from mantagrid.reproduce.claims import ClaimResult
from mantagrid.reproduce.plan import PlannedPart, RunSettings
from mantagrid.reproduce.rules import FAILS, HOLDS, NOT_MEASURED

VERSIONED = ("numpy", "mujoco", "pyarrow", "matplotlib", "pydantic")
MARK = {HOLDS: "✅", FAILS: "❌", NOT_MEASURED: "⬜"}


@dataclass(frozen=True)
class ReportFiles:
    markdown: Path
    html: Path


def summary_line(results: Sequence[ClaimResult]) -> str:
    """``K of N claims hold (M not measured)``."""
    verdicts = [r.judgement.verdict for r in results]
    holds, unmeasured = verdicts.count(HOLDS), verdicts.count(NOT_MEASURED)
    return f"{holds} of {len(verdicts)} claims hold ({unmeasured} not measured)"


def environment(settings: RunSettings) -> list[tuple[str, str]]:
    """What the report was made on: the command, backend, sheet, git SHA, versions."""
    from mantagrid import __version__

    if settings.backend != "fabric":
        sheet = f"none ({settings.backend} backend: the computed surface)"
    elif settings.fabric_config is not None:
        sheet = f"fabric config {settings.fabric_config}"
    else:
        sheet = settings.fabric
    versions = [f"mantagrid {__version__}", f"python {sys.version.split()[0]}"]
    versions += [f"{n} {package_version(n) or 'not installed'}" for n in VERSIONED]
    return [
        ("command", settings.command()),
        ("run", "quick subset" if settings.quick else "full (every experiment as docs/results)"),
        ("platform", "the experiments' grids (2x2 as the paper's hardware; 3x3, 1x4 beyond)"),
        ("backend", settings.backend),
        ("sheet", sheet),
        ("git sha", git_sha() or "unknown"),
        ("versions", ", ".join(versions)),
    ]


def _figure(result: ClaimResult, out_dir: Path) -> str | None:
    """The claim's figure relative to ``out_dir``, where the file exists."""
    if result.claim.figure is None:
        return None
    path = out_dir / result.claim.part / result.claim.figure
    return path.relative_to(out_dir).as_posix() if path.is_file() else None


def _groups(
    results: Sequence[ClaimResult], parts: Sequence[PlannedPart]
) -> list[tuple[str, str, list[ClaimResult]]]:
    """Claims by part, in the plan's order: (part name, title, claims)."""
    titles = {p.part.name: p.part.title for p in parts}
    order = [p.part.name for p in parts]
    names = list(dict.fromkeys([*order, *(r.claim.part for r in results)]))
    return [
        (name, titles.get(name, f"{name} (not in this run)"), group)
        for name in names
        if (group := [r for r in results if r.claim.part == name])
    ]


def _anchor(text: str) -> str:
    """A heading's anchor as GitHub makes it (letters, digits, ``-`` and ``_`` kept)."""
    return "".join(c if c.isalnum() or c in "-_" else "-" for c in text.lower())


def _ours(result: ClaimResult) -> str:
    prefix = "ours (our method, not the paper's): " if result.claim.ours_rule else ""
    return prefix + result.judgement.ours


def markdown(
    results: Sequence[ClaimResult], parts: Sequence[PlannedPart], settings: RunSettings
) -> str:
    out_dir = settings.out_dir
    lines = ["# The paper's claims, reproduced", "", f"**{summary_line(results)}**", ""]
    lines += [
        f"- {key}: `{value}`" if key == "command" else f"- {key}: {value}"
        for key, value in environment(settings)
    ]
    lines += ["", "| claim | verdict | paper | ours |", "|---|---|---|---|"]
    for r in results:
        cells = [
            f"[{r.claim.id}](#{_anchor(r.claim.id)})",
            f"{MARK[r.judgement.verdict]} {r.verdict_text}",
            r.claim.paper,
            _ours(r),
        ]
        lines.append("| " + " | ".join(c.replace("|", "/") for c in cells) + " |")
    for name, title, group in _groups(results, parts):
        lines += ["", f"## {title}", "", f"Rows: `{name}/rows/`."]
        for r in group:
            figure = _figure(r, out_dir)
            lines += [
                "",
                f"### {r.claim.id}",
                "",
                f"- claim: {r.claim.statement}",
                f"- the paper: {r.claim.paper}",
                f"- ours: {_ours(r)}",
                f"- verdict: **{r.verdict_text}**",
                f"- judged on: {r.claim.rows}",
                f"- made by: `{r.command}`" if r.command else "- made by: (not run)",
                f"- figure: ![{r.claim.figure}]({figure})" if figure else "- figure: —",
            ]
    return "\n".join(lines) + "\n"


CSS = """
body{font-family:system-ui,sans-serif;max-width:70em;margin:2em auto;padding:0 1em;
color:#222;line-height:1.4}
table{border-collapse:collapse;font-size:.9em}td,th{border:1px solid #ccc;padding:.3em .5em;
vertical-align:top}th{background:#f0f2f5}.holds{color:#11772d}.does-not-hold{color:#b3261e}
.not-measured{color:#666}.summary{font-size:1.3em;font-weight:bold}img{max-width:100%}
section{border-top:1px solid #ddd;margin-top:1.5em}code{background:#f4f4f4;padding:0 .2em}
"""


def _data_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _html_claim(r: ClaimResult, figure_ids: dict[str, str]) -> list[str]:
    e = html.escape
    css = _anchor(r.judgement.verdict)
    figure = figure_ids.get(r.claim.figure or "", "")
    made = f"<code>{e(r.command)}</code>" if r.command else "(not run)"
    return [
        f'<h3 id="{_anchor(r.claim.id)}">{e(r.claim.id)}</h3><ul>',
        f"<li>claim: {e(r.claim.statement)}</li><li>the paper: {e(r.claim.paper)}</li>",
        f"<li>ours: {e(_ours(r))}</li>",
        f'<li>verdict: <b class="{css}">{e(r.verdict_text)}</b></li>',
        f"<li>judged on: {e(r.claim.rows)}</li><li>made by: {made}</li>",
        f'<li>figure: <a href="#{figure}">{e(r.claim.figure or "")}</a></li>'
        if figure
        else "<li>figure: —</li>",
        "</ul>",
    ]


def html_report(
    results: Sequence[ClaimResult], parts: Sequence[PlannedPart], settings: RunSettings
) -> str:
    e = html.escape
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        "<title>The paper's claims, reproduced</title>",
        f"<style>{CSS}</style></head><body>",
        "<h1>The paper's claims, reproduced</h1>",
        f'<p class="summary">{e(summary_line(results))}</p><ul>',
        *(f"<li>{e(k)}: {e(v)}</li>" for k, v in environment(settings)),
        "</ul><table><tr><th>claim</th><th>verdict</th><th>paper</th><th>ours</th></tr>",
    ]
    for r in results:
        out.append(
            f'<tr><td><a href="#{_anchor(r.claim.id)}">{e(r.claim.id)}</a></td>'
            f'<td class="{_anchor(r.judgement.verdict)}">{e(r.verdict_text)}</td>'
            f"<td>{e(r.claim.paper)}</td><td>{e(_ours(r))}</td></tr>"
        )
    out.append("</table>")
    for name, title, group in _groups(results, parts):
        out.append(f"<section><h2>{e(title)}</h2><p>Rows: <code>{e(name)}/rows/</code>.</p>")
        figure_ids: dict[str, str] = {}
        for r in group:
            figure = _figure(r, settings.out_dir)
            if figure is None or r.claim.figure in figure_ids:
                continue
            anchor = "fig-" + _anchor(figure)
            figure_ids[r.claim.figure or ""] = anchor
            out.append(
                f'<figure id="{anchor}"><img alt="{e(figure)}" '
                f'src="{_data_uri(settings.out_dir / figure)}"><figcaption>{e(figure)}'
                "</figcaption></figure>"
            )
        for r in group:
            out += _html_claim(r, figure_ids)
        out.append("</section>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def write_report(
    results: Sequence[ClaimResult], parts: Sequence[PlannedPart], settings: RunSettings
) -> ReportFiles:
    """Write ``report.md`` and ``report.html`` into the output folder."""
    settings.out_dir.mkdir(parents=True, exist_ok=True)
    md = settings.out_dir / "report.md"
    md.write_text(markdown(results, parts, settings))
    page = settings.out_dir / "report.html"
    page.write_text(html_report(results, parts, settings))
    return ReportFiles(md, page)
