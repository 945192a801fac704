"""Compare two reach-suite folders task by task (for instance the surface against the fabric).

Both folders must come from ``mantagrid experiment reach-suite`` with the same task draws
(same ``--grid``, ``--repeats`` / ``--tasks`` and ``--seed``); their rows are matched by
the task's key without the backend's prefix (``surface-``, ``cfg-<hash>-``, ``taut-`` ...),
and a task whose start or target differ is refused. Prints, and with ``--out`` writes as
Markdown: per task each side's outcome and final error, then how often success agrees, how
many each side reaches, and where both reach how many final errors are within 1 cm.

Usage::

    python scripts/compare_reach_suites.py A_FOLDER B_FOLDER [--names fabric,surface]
        [--out FILE.md]
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Any

PREFIX = re.compile(r"^(?:cfg-[0-9a-f]+-|surface-(?:taut-|draped-)?|taut-|draped-)")
TASK = re.compile(r"^t\d{3}-")
WITHIN_M = 0.01


def task_rows(folder: Path) -> dict[str, dict[str, Any]]:
    """The folder's rows by task key (without the backend's prefix)."""
    rows = {}
    for path in sorted((folder / "rows").glob("*.json")):
        key = PREFIX.sub("", path.stem)
        if TASK.match(key):
            rows[key] = json.loads(path.read_text())
    if not rows:
        raise SystemExit(f"error: no reach-suite rows under {folder / 'rows'}")
    return rows


def compare(a: dict[str, dict[str, Any]], b: dict[str, dict[str, Any]], names: list[str]) -> str:
    common = sorted(set(a) & set(b))
    if not common:
        raise SystemExit("error: the two folders share no task")
    for key in common:
        if a[key]["start"] != b[key]["start"] or a[key]["target"] != b[key]["target"]:
            raise SystemExit(f"error: task {key} differs (start or target): other draws")
    lines = [
        f"| task | {names[0]} | {names[0]} error m | {names[1]} | {names[1]} error m |",
        "|---|---|---|---|---|",
    ]
    for key in common:
        ra, rb = a[key], b[key]
        lines.append(
            f"| {key} | {ra['outcome']} | {ra['final_error_m']:.3f} | {rb['outcome']} | "
            f"{rb['final_error_m']:.3f} |"
        )
    agree = sum(a[k]["success"] == b[k]["success"] for k in common)
    both = [k for k in common if a[k]["success"] and b[k]["success"]]
    close = sum(abs(a[k]["final_error_m"] - b[k]["final_error_m"]) <= WITHIN_M for k in both)
    summary = (
        f"Success agrees in {agree} of {len(common)} tasks; {names[0]} reaches "
        f"{sum(a[k]['success'] for k in common)}, {names[1]} "
        f"{sum(b[k]['success'] for k in common)}; where both reach ({len(both)}), the final "
        f"errors are within 1 cm of each other in {close}."
    )
    return "\n".join([summary, "", *lines, ""])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    parser.add_argument("--names", default="A,B", help="the two sides' names, comma-separated")
    parser.add_argument("--out", type=Path, default=None, help="write the table here (Markdown)")
    args = parser.parse_args(argv)
    names = args.names.split(",")
    if len(names) != 2:
        raise SystemExit("error: --names takes two names, comma-separated")
    text = compare(task_rows(args.a), task_rows(args.b), names)
    print(text)
    if args.out is not None:
        command = " ".join(["python scripts/compare_reach_suites.py", *sys.argv[1:]])
        title = f"# Reach suite, task by task: {names[0]} and {names[1]}"
        args.out.write_text(f"{title}\n\nMade by `{command}`.\n\n{text}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
