"""Result tables (markdown beside CSV), their cells, and small statistics."""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any


def fmt(value: Any, digits: int = 3) -> str:
    """A table cell: numbers rounded, None as an em dash."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if not math.isfinite(value):
            return "—"
        return f"{value:.{digits}f}"
    return str(value)


def markdown_table(columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> str:
    head = "| " + " | ".join(columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    body = ["| " + " | ".join(fmt(row.get(c)) for c in columns) + " |" for row in rows]
    return "\n".join([head, rule, *body])


def write_table(
    out_dir: Path,
    name: str,
    columns: Sequence[str],
    rows: Sequence[Mapping[str, Any]],
    *,
    title: str,
    notes: str = "",
    command: str = "",
) -> tuple[Path, Path, str]:
    """Write ``<name>.md`` (title, command, table, notes) and ``<name>.csv``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    table = markdown_table(columns, rows)
    parts = [f"# {title}", ""]
    if command:
        parts += [f"Made by `{command}`.", ""]
    parts += [table, ""]
    if notes:
        parts += [notes.strip(), ""]
    md_path = out_dir / f"{name}.md"
    md_path.write_text("\n".join(parts))
    csv_path = out_dir / f"{name}.csv"
    with csv_path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_csv_cell(row.get(c)) for c in columns])
    return md_path, csv_path, table


def _csv_cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return value


def mean(values: Sequence[float | None]) -> float | None:
    """The mean of the finite values (None where there are none)."""
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return sum(finite) / len(finite) if finite else None
