"""Experiment reports: ``report.md``, the data as JSON and PNG plots in one folder."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, never a window
import matplotlib.pyplot as plt

#: Progress callback: (completed units, total units, what is running).
Progress = Callable[[int, int, str], None]


def no_progress(done: int, total: int, label: str) -> None:
    """A progress callback that ignores its calls."""


@dataclass(frozen=True)
class Report:
    """One experiment's results.

    Attributes:
        name: Experiment name ("tilt", "table5", ...).
        markdown: The human-readable report.
        data: Everything measured, as JSON-ready data.
        figures: PNG file name -> matplotlib figure.
    """

    name: str
    markdown: str
    data: dict
    figures: dict

    def write(self, folder: str | Path) -> list[Path]:
        """Write ``report.md``, ``<name>.json`` and the figures into ``folder``."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        written = [folder / "report.md", folder / f"{self.name}.json"]
        written[0].write_text(self.markdown)
        written[1].write_text(json.dumps(_plain(self.data), indent=2) + "\n")
        for filename, figure in self.figures.items():
            path = folder / filename
            figure.savefig(path, dpi=120, bbox_inches="tight")
            plt.close(figure)
            written.append(path)
        return written


def _plain(value):
    """JSON-ready copy: infinities and NaN as strings, tuples as lists."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if hasattr(value, "item"):  # numpy scalars
        return _plain(value.item())
    return value


def physics_section(settings, friction: dict[str, float], extra=()) -> str:
    """The "Physics settings" section every report prints: each setting with its reason, and
    the combined robot/world friction read back from the engine.

    Args:
        settings: The ``SimSettings`` used.
        friction: ``{"ground": mu, "rungs": mu}`` as ``sim.physics.engine_friction`` reads it.
        extra: More (name, value, reason) rows (an experiment's own constants).
    """
    rows = [list(row) for row in settings.describe()]
    for kind, mu in sorted(friction.items()):
        rows.append(
            [f"friction ({kind})", f"{mu:g}", "combined robot/world value read back from PyBullet"]
        )
    rows += [list(row) for row in extra]
    return "\n".join(
        [
            "## Settings",
            "",
            "A pose **held** when its base ended within drift_limit of its start, no holding "
            "limb lost its hold for lost_after and no holding pad moved more than slip_distance.",
            "",
            markdown_table(["setting", "value", "why"], rows),
            "",
        ]
    )


def markdown_table(header: list[str], rows: list[list]) -> str:
    """A GitHub-flavoured Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines)
