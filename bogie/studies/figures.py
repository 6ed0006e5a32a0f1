"""Interactive figures of the study's views (``shared/spec/figures.md``), built with Plotly.

Functions return ``plotly.graph_objects.Figure`` objects (for notebooks) or a self-contained HTML
page as a string (plotly.js embedded: opens offline). Plotly is imported on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from plotly.graph_objects import Figure

    from bogie.studies.sweep import SweepResult

# Sigma1 and R(Sigma2) per direction: same hue family, two colours.
_COLOURS = {
    ("up", 1): "#1f77b4",
    ("up", 2): "#ff7f0e",
    ("down", 1): "#2ca02c",
    ("down", 2): "#d62728",
}


def _section_values(
    records: list[Any], column: int, section: int
) -> tuple[list[float], list[float], list[str]]:
    """Speeds, values [mm] and labels of one section's points; section 2 as its R-image."""
    speeds: list[float] = []
    values: list[float] = []
    labels: list[str] = []
    for record in records:
        points = record.section1 if section == 1 else record.section2
        # R: y -> -y maps Sigma2 onto the side of Sigma1.
        shown = points[:, column] if section == 1 else -points[:, column]
        speeds.extend([record.value] * shown.size)
        values.extend((shown * 1e3).tolist())
        labels.extend([record.classification.label] * shown.size)
    return speeds, values, labels


def resultant_diagram(result: SweepResult, component: str = "yt") -> Figure:
    """Views 4 to 6: for each sweep direction a panel of the Sigma1 values and the R-images of
    the Sigma2 values of ``component`` against the speed, in two colours (they coincide where
    the motion is symmetric), with the transitions marked; below, the hysteresis panel
    overlays the up and the down sweep. Hover shows speed, value and classification."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    if component not in result.components:
        raise ValueError(f"component {component!r} was not kept; kept: {result.components}")
    column = result.components.index(component)
    directions = [d for d in ("up", "down") if result.direction(d)]
    titles = [f"{d} sweep: Σ1 and R(Σ2)" for d in directions]
    if len(directions) == 2:
        titles.append("hysteresis: up and down sweeps overlaid")
    figure = make_subplots(
        rows=len(titles), cols=1, shared_xaxes=True, subplot_titles=titles, vertical_spacing=0.06
    )
    transitions = result.transitions()
    peak = max((float(r.peaks[column]) for r in result.records if np.isfinite(r.peaks[column])),
               default=0.0) * 1e3  # fmt: skip
    for row, direction in enumerate(directions, start=1):
        records = result.direction(direction)
        for section in (1, 2):
            speeds, values, labels = _section_values(records, column, section)
            name = f"{direction}: {'Σ1' if section == 1 else 'R(Σ2)'}"
            figure.add_trace(
                go.Scattergl(
                    x=speeds, y=values, mode="markers", name=name, customdata=labels,
                    marker={"size": 3, "color": _COLOURS[(direction, section)]},
                    hovertemplate=(f"{name}<br>V = %{{x:.3f}} m/s<br>{component} = "
                                   "%{y:.4f} mm<br>%{customdata}<extra></extra>"),
                ),
                row=row, col=1,
            )  # fmt: skip
            if len(directions) == 2:
                figure.add_trace(
                    go.Scattergl(
                        x=speeds, y=values, mode="markers", name=name, showlegend=False,
                        marker={"size": 3, "color": _COLOURS[(direction, section)]},
                        customdata=labels, hoverinfo="skip",
                    ),
                    row=len(titles), col=1,
                )  # fmt: skip
        found = transitions.get(direction, [])
        if found:
            figure.add_trace(
                go.Scatter(
                    x=[0.5 * (t.before + t.after) for t in found], y=[peak * 1.1] * len(found),
                    mode="markers", name=f"{direction}: transitions",
                    marker={"symbol": "triangle-down", "size": 9,
                            "color": _COLOURS[(direction, 1)]},
                    customdata=[f"{t.before:g} → {t.after:g} m/s: {t.label}" for t in found],
                    hovertemplate="%{customdata}<extra></extra>",
                ),
                row=row, col=1,
            )  # fmt: skip
    for row in range(1, len(titles) + 1):
        figure.update_yaxes(title_text=f"{component} [mm]", row=row, col=1)
    figure.update_xaxes(title_text="speed V [m/s]", row=len(titles), col=1)
    figure.update_layout(
        title="Resultant bifurcation diagram (Σ1 and R(Σ2) coincide where the motion is symmetric)",
        template="plotly_white",
        legend={"itemsizing": "constant"},
        hovermode="closest",
        height=330 * len(titles) + 120,
    )
    return figure


def to_html(figure: Figure, title: str = "bogie-lab") -> str:
    """A self-contained HTML page (plotly.js embedded) showing ``figure``."""
    html: Any = figure.to_html(full_html=True, include_plotlyjs=True)
    return str(html).replace("<head>", f"<head><title>{title}</title>", 1)
