"""The panel listing each estimator's verdict (colour and strength ratio), where the shown pose
comes from, the force scale and the time the last update took."""

from __future__ import annotations

import html
import math

import numpy as np

from web.contact_view import verdict_color
from web.evaluation import PoseEvaluation

METHOD_NOTES = {
    "lp": "exact, force-limited",
    "minkowski": "paper's fix (explicit sum)",
    "hull": "paper's estimator",
    "cone": "no force limits",
    "zmp": "flat ground only",
}


def _cell_color(status: str) -> str:
    r, g, b = verdict_color(status)
    return f"rgb({r},{g},{b})"


def verdict_html(evaluation: PoseEvaluation | None, *, error: str = "") -> str:
    """The verdict table as HTML; every row reads ``<method> <status> <ratio>``."""
    if evaluation is None:
        message = html.escape(error or "no pose")
        return f'<div id="rung-verdict"><b>no verdict</b>: {message}</div>'
    rows = []
    for method, verdict in evaluation.verdicts.items():
        text = html.escape(verdict.text if len(verdict.text) < 90 else verdict.text[:87] + "...")
        rows.append(
            f'<tr data-method="{method}"><td><b>{method}</b></td>'
            f'<td style="color:{_cell_color(verdict.status)};font-weight:bold">{text}</td>'
            f'<td style="color:#777">{METHOD_NOTES.get(method, "")}</td></tr>'
        )
    inside = "inside" if evaluation.com_in_region else "outside"
    return (
        '<div id="rung-verdict" style="font-size:0.85em">'
        '<table style="width:100%">' + "".join(rows) + "</table>"
        f"<div>CoM {inside} the stance's feasible CoM region (cyan polygon)</div></div>"
    )


def format_ms(seconds: float) -> str:
    return f"{seconds * 1e3:.1f} ms"


class VerdictPanel:
    """Verdicts, the pose's origin and metrics, scale and latency, in the caller's server."""

    def __init__(self, server, *, force_scale: float) -> None:
        with server.gui.add_folder("Verdict"):
            self.source = server.gui.add_markdown("**pose**: none")
            self.table = server.gui.add_html(verdict_html(None))
            self.metrics = server.gui.add_markdown("")
            server.gui.add_markdown(
                f"Force arrows (magenta, lp's supporting forces): {force_scale * 1e3:g} mm per "
                f"N, so 100 N is {100 * force_scale * 100:g} cm. Orange: friction pyramids; "
                "sphere: CoM (green stable, red unstable under lp) and its vertical projection."
            )
            self.latency = server.gui.add_markdown("update: -")

    def show(self, source: str, evaluation: PoseEvaluation | None, *, metrics: str = "",
             error: str = "") -> None:
        self.source.content = source
        self.table.content = verdict_html(evaluation, error=error)
        self.metrics.content = metrics

    def show_latency(self, last, recent) -> None:
        """The last update's times and the median over ``recent`` (UpdateTimings)."""
        median = float(np.median([t.total for t in recent])) if recent else math.nan
        cpu = float(np.median([t.cpu for t in recent])) if recent else math.nan
        self.latency.content = (
            f"update: {format_ms(last.total)} (estimators {format_ms(last.evaluation)}, CPU "
            f"{format_ms(last.cpu)}); median of the last {len(recent)}: {format_ms(median)} "
            f"(CPU {format_ms(cpu)})"
        )
