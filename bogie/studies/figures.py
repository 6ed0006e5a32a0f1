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


def resultant_diagram(result: SweepResult, component: str = "yt") -> Figure:
    """Views 4 to 6: Sigma1 values and R-images of Sigma2 values of ``component`` against the
    speed, in two colours per sweep direction (up and down overlaid show hysteresis). Hover
    shows speed, value and the classification; the transitions are listed as a trace too."""
    import plotly.graph_objects as go

    if component not in result.components:
        raise ValueError(f"component {component!r} was not kept; kept: {result.components}")
    column = result.components.index(component)
    figure = go.Figure()
    for direction in ("up", "down"):
        records = result.direction(direction)
        if not records:
            continue
        for section in (1, 2):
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
            name = f"{direction}: {'Σ1' if section == 1 else 'R(Σ2)'}"
            figure.add_trace(
                go.Scattergl(
                    x=speeds,
                    y=values,
                    mode="markers",
                    name=name,
                    marker={"size": 3, "color": _COLOURS[(direction, section)]},
                    customdata=labels,
                    hovertemplate=(
                        f"{name}<br>V = %{{x:.3f}} m/s<br>{component} = %{{y:.4f}} mm"
                        "<br>%{customdata}<extra></extra>"
                    ),
                )
            )
    transitions = result.transitions()
    for direction, found in transitions.items():
        if not found:
            continue
        top = max(
            (float(np.max(np.abs(r.peaks[column]))) for r in result.records if r.peaks.size),
            default=0.0,
        )
        figure.add_trace(
            go.Scatter(
                x=[0.5 * (t.before + t.after) for t in found],
                y=[top * 1e3 * (1.08 if direction == "up" else 1.16)] * len(found),
                mode="markers",
                marker={"symbol": "triangle-down", "size": 9, "color": _COLOURS[(direction, 1)]},
                name=f"{direction}: transitions",
                customdata=[f"{t.before:g} → {t.after:g} m/s: {t.label}" for t in found],
                hovertemplate="%{customdata}<extra></extra>",
            )
        )
    figure.update_layout(
        title="Resultant bifurcation diagram: Σ1 and R(Σ2), "
        "coinciding where the motion is symmetric",
        xaxis_title="speed V [m/s]",
        yaxis_title=f"{component} on the section [mm]",
        template="plotly_white",
        legend={"itemsizing": "constant"},
        hovermode="closest",
    )
    return figure


def to_html(figure: Figure, title: str = "bogie-lab") -> str:
    """A self-contained HTML page (plotly.js embedded) showing ``figure``."""
    html: Any = figure.to_html(full_html=True, include_plotlyjs=True)
    return str(html).replace("<head>", f"<head><title>{title}</title>", 1)
