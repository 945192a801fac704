"""Judge the paper's claims (``mantagrid reproduce``'s 46 rules) on rows already made.

``mantagrid reproduce`` runs its parts and judges their rows. This judges the rows stored in
existing experiment folders instead (for instance the tables in ``docs/results/``, made by
``mantagrid experiment``), with the same rules (``mantagrid.reproduce.claims``). Every row in
a folder's ``rows/`` counts; nothing is run. A part given no folder is "not measured (not
run)".

Usage::

    python scripts/judge_claims.py \
        --part passing-timed=docs/results/draped-calibrated/passing-timed \
        --part interference=docs/results/draped-calibrated/interference ... [--markdown OUT.md]

The parts: passing-timed, passing-closed-loop, directional-timed, directional-closed-loop,
target-reaching, multi-object, interference. Prints one line per claim and the count.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path
from typing import Any

from mantagrid.reproduce.claims import ClaimResult, judge_all
from mantagrid.reproduce.plan import PARTS


def _rows(folder: Path, part: str) -> list[dict[str, Any]]:
    """The rows of ``folder``; a mixed folder (passing, directional: both modes) is cut to
    the part's mode."""
    rows = [json.loads(p.read_text()) for p in sorted((folder / "rows").glob("*.json"))]
    mode = dict(next(p.options for p in PARTS if p.name == part)).get("mode")
    return [r for r in rows if mode is None or r.get("mode", mode) == mode]


def _parse(specs: list[str]) -> dict[str, list[Path]]:
    """PART=FOLDER[,FOLDER...] specs: each part's folders (their rows are judged together,
    for instance a case run into a folder of its own)."""
    names = {p.name for p in PARTS}
    out: dict[str, list[Path]] = {}
    for spec in specs:
        part, _, text = spec.partition("=")
        if part not in names or not text:
            raise SystemExit(f"--part {spec!r}: expected PART=FOLDER, PART one of {sorted(names)}")
        for folder in text.split(","):
            if not (Path(folder) / "rows").is_dir():
                raise SystemExit(f"--part {spec!r}: {folder}/rows is not a folder")
            out.setdefault(part, []).append(Path(folder))
    return out


def _markdown(results: list[ClaimResult], folders: dict[str, list[Path]]) -> str:
    lines = [
        "| claim | paper | ours | verdict | rows |",
        "|---|---|---|---|---|",
    ]
    for r in results:
        where = ", ".join(str(f) for f in folders.get(r.claim.part, [])) or "—"
        lines.append(
            f"| {r.claim.statement} | {r.claim.paper} | {r.judgement.ours} | {r.verdict_text} "
            f"| {where} |"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--part", action="append", default=[], help="PART=FOLDER[,FOLDER...] (repeatable)"
    )
    parser.add_argument("--markdown", type=Path, help="also write the verdicts as a table")
    args = parser.parse_args()
    folders = _parse(args.part)
    rows = {part: [r for f in fs for r in _rows(f, part)] for part, fs in folders.items()}
    results = judge_all(rows)
    for r in results:
        print(f"{r.verdict_text:28s} {r.claim.id:40s} {r.judgement.ours}")
    counts = Counter(r.verdict_text for r in results)
    print(", ".join(f"{n} {verdict}" for verdict, n in counts.most_common()), f"of {len(results)}")
    if args.markdown:
        args.markdown.write_text(_markdown(results, folders))
        print(f"wrote {args.markdown}")


if __name__ == "__main__":
    main()
