"""Interactive figures of the study's views (``docs/figures.md``), built with Plotly.

Functions return ``plotly.graph_objects.Figure`` objects (for notebooks) or a self-contained HTML
page as a string (plotly.js embedded: opens offline). Plotly is imported on first use.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from bogie.studies.figure_style import (
    AXIS_NUMBERS,
    BRANCH_COLOURS,
    COLOURS,
    EXPORT,
    OTHER_BRANCH_COLOUR,
    OVERLAY_BRANCH_COLOUR,
    OVERLAY_MEASURES,
    SPECTRUM_RANGE,
    dominant_frequency,
    section_axis_range,
    spectrum_labels,
)

if TYPE_CHECKING:
    from plotly.graph_objects import Figure

    from bogie.studies.analyze import Analysis
    from bogie.studies.sweep import SweepResult

# Sigma1 and R(Sigma2) per direction: same hue family, two colours.
_COLOURS = {(d, int(s)): colour for key, colour in COLOURS.items() for d, s in [key.split("-")]}


def _finish(figure: Figure) -> Figure:
    """The conventions of every figure (``bogie.studies.figure_style``): one number format on
    every axis."""
    figure.update_xaxes(**AXIS_NUMBERS)
    figure.update_yaxes(**AXIS_NUMBERS)
    return figure


def _peak_mm(records: list[Any], column: int) -> float:
    """The largest amplitude [mm] of component ``column`` over sweep records (NaN-free)."""
    sizes = (float(r.amplitudes[column]) for r in records)
    return max((size for size in sizes if np.isfinite(size)), default=0.0) * 1e3


def _least_span(values: list[float], amplitude: float) -> dict[str, Any]:
    """The axis settings of a section map showing ``values`` (figure_style.section_axis_range):
    a fixed range where they spread less than the least span, else autoscale."""
    shown = section_axis_range(values, amplitude)
    return {} if shown is None else {"range": shown, "autorange": False}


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
    peak = _peak_mm(result.records, column)
    shown: list[float] = []  # every value drawn, for the least span of the value axes
    for row, direction in enumerate(directions, start=1):
        records = result.direction(direction)
        for section in (1, 2):
            speeds, values, labels = _section_values(records, column, section)
            shown += values
            name = f"{direction}: {'Σ1' if section == 1 else 'R(Σ2)'}"
            figure.add_trace(
                go.Scattergl(
                    x=speeds,
                    y=values,
                    mode="markers",
                    name=name,
                    customdata=labels,
                    marker={"size": 3, "color": _COLOURS[(direction, section)]},
                    hovertemplate=(
                        f"{name}<br>V = %{{x:.3f}} m/s<br>{component} = "
                        "%{y:.4f} mm<br>%{customdata}<extra></extra>"
                    ),
                ),
                row=row,
                col=1,
            )
            if len(directions) == 2:
                figure.add_trace(
                    go.Scattergl(
                        x=speeds,
                        y=values,
                        mode="markers",
                        name=name,
                        showlegend=False,
                        marker={"size": 3, "color": _COLOURS[(direction, section)]},
                        customdata=labels,
                        hoverinfo="skip",
                    ),
                    row=len(titles),
                    col=1,
                )
        found = transitions.get(direction, [])
        shown += [peak * 1.1] * len(found)  # (the marks stay in view)
        if found:
            figure.add_trace(
                go.Scatter(
                    x=[0.5 * (t.before + t.after) for t in found],
                    y=[peak * 1.1] * len(found),
                    mode="markers",
                    name=f"{direction}: transitions",
                    marker={
                        "symbol": "triangle-down",
                        "size": 9,
                        "color": _COLOURS[(direction, 1)],
                    },
                    customdata=[f"{t.before:g} → {t.after:g} m/s: {t.label}" for t in found],
                    hovertemplate="%{customdata}<extra></extra>",
                ),
                row=row,
                col=1,
            )
    for row in range(1, len(titles) + 1):
        figure.update_yaxes(
            title_text=f"{component} [mm]", row=row, col=1, **_least_span(shown, peak)
        )
    figure.update_xaxes(title_text="speed V [m/s]", row=len(titles), col=1)
    figure.update_layout(
        title="Resultant bifurcation diagram (Σ1 and R(Σ2) coincide where the motion is symmetric)",
        template="plotly_white",
        legend={"itemsizing": "constant"},
        hovermode="closest",
        height=330 * len(titles) + 120,
    )
    return _finish(figure)


def to_html(figure: Figure, title: str = "bogie-lab", *more: Figure) -> str:
    """A self-contained HTML page (plotly.js embedded once) showing ``figure`` and ``more``
    figures below it."""
    config = {
        "displaylogo": False,
        "toImageButtonOptions": {
            "format": "png",
            "width": EXPORT["width"],
            "height": EXPORT["height"],
        },
    }
    html = str(figure.to_html(full_html=True, include_plotlyjs=True, config=config))
    extra = "".join(
        str(f.to_html(full_html=False, include_plotlyjs=False, config=config)) for f in more
    )
    html = html.replace("</body>", f"{extra}</body>", 1) if extra else html
    return html.replace("<head>", f"<head><title>{title}</title>", 1)


def spectrum_title(spectrum: dict[str, Any] | None) -> str:
    """View 8's title: the component, the dominant frequency (the highest peak), and what the
    spectrum is: a line spectrum with its base frequency f0, or broadband."""
    if spectrum is None:
        return "power spectrum of yt"
    title = f"power spectrum of {spectrum['component']}"
    dominant = dominant_frequency(spectrum)
    if dominant is None:
        return title
    title += f": dominant {dominant:.3f} Hz"
    if spectrum.get("broadband"):
        return title + ", broadband"
    base = spectrum.get("base_frequency")
    return title + (f", line spectrum, f0 = {base:.3f} Hz" if base else "")


def analysis_figure(analysis: Analysis | dict[str, Any]) -> Figure:
    """Views 7 to 11 at one speed: phase trajectory (yt vs yw1), time series of yt, projected
    Poincaré maps (yt, yw1) on Sigma1 and on Sigma2 side by side, the power spectrum with its
    peaks marked, its dominant frequency in the title and a line spectrum's harmonics labelled
    (``figure_style.spectrum_labels``), and the convergence of the Lyapunov exponents. From an
    :class:`Analysis` or its ``bogie.analysis`` document."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    document = analysis if isinstance(analysis, dict) else analysis.to_dict()
    trajectory = document["trajectory"]
    yt, yw1 = np.array(trajectory["yt"]) * 1e3, np.array(trajectory["yw1"]) * 1e3
    label = document["classification"]["label"]
    spectrum = document["spectrum"]
    titles = (
        "phase trajectory: yt vs yw1",
        "time series: yt(t)",
        "Poincaré map on Σ1: (yt, yw1)",
        "Poincaré map on Σ2: (yt, yw1)",
        spectrum_title(spectrum),
        "Lyapunov exponents: running estimates",
    )
    figure = make_subplots(
        rows=3, cols=2, subplot_titles=titles, vertical_spacing=0.09, horizontal_spacing=0.08
    )
    figure.add_trace(
        go.Scattergl(
            x=yw1, y=yt, mode="lines", name="trajectory", line={"width": 1, "color": "#1f77b4"}
        ),
        row=1,
        col=1,
    )
    figure.add_trace(
        go.Scattergl(
            x=trajectory["t"],
            y=yt,
            mode="lines",
            name="yt(t)",
            line={"width": 1, "color": "#1f77b4"},
        ),
        row=1,
        col=2,
    )
    for col, section in ((1, 1), (2, 2)):
        points = document[f"sigma{section}"]
        figure.add_trace(
            go.Scattergl(
                x=np.array(points["yt"]) * 1e3,
                y=np.array(points["yw1"]) * 1e3,
                mode="markers",
                name=f"Σ{section}",
                marker={"size": 5, "color": _COLOURS[("up", section)]},
            ),
            row=2,
            col=col,
        )
    if spectrum is not None:
        figure.add_trace(
            go.Scatter(
                x=spectrum["frequency"],
                y=spectrum["power"],
                mode="lines",
                name="PSD",
                line={"width": 1, "color": "#444"},
            ),
            row=3,
            col=1,
        )
        peaks = spectrum["peaks"]
        figure.add_trace(
            go.Scatter(
                x=[p["frequency"] for p in peaks],
                y=[p["power"] for p in peaks],
                mode="markers",
                name="peaks",
                marker={"color": "#d62728", "size": 7},
                hovertemplate="%{x:.4f} Hz<br>%{y:.3g}<extra></extra>",
            ),
            row=3,
            col=1,
        )
        figure.update_yaxes(type="log", title_text="PSD [m²/Hz]", row=3, col=1)
        figure.update_xaxes(title_text="frequency [Hz]", range=SPECTRUM_RANGE, row=3, col=1)
    if document["lyapunov"] is not None:
        result = document["lyapunov"]
        running = np.array(result["running"])
        for k in range(running.shape[1]):
            figure.add_trace(
                go.Scatter(
                    x=result["times"],
                    y=running[:, k],
                    mode="lines",
                    name=f"λ{k + 1} = {result['exponents'][k]:+.4f} ± {result['error'][k]:.4f}",
                ),
                row=3,
                col=2,
            )
        check = document["lyapunov_check"]
        if check is not None:
            figure.add_trace(
                go.Scatter(
                    x=check["times"],
                    y=np.array(check["running"])[:, 0],
                    mode="lines",
                    line={"dash": "dot"},
                    name=f"λ1 (two trajectories) = {check['exponents'][0]:+.4f}",
                ),
                row=3,
                col=2,
            )
        figure.update_yaxes(title_text="λ [1/s]", row=3, col=2)
        figure.update_xaxes(title_text="time [s]", row=3, col=2)
    figure.update_xaxes(title_text="yw1 [mm]", row=1, col=1)
    figure.update_yaxes(title_text="yt [mm]", row=1, col=1)
    figure.update_xaxes(title_text="t [s] after the transient", row=1, col=2)
    amplitude = {
        name: 1e3 * (document.get("amplitude") or {}).get(name, math.nan) for name in ("yt", "yw1")
    }
    for col in (1, 2):
        points = document[f"sigma{col}"]
        map_yt, map_yw1 = ([1e3 * v for v in points[name]] for name in ("yt", "yw1"))
        figure.update_xaxes(
            title_text="yt [mm]", row=2, col=col, **_least_span(map_yt, amplitude["yt"])
        )
        figure.update_yaxes(
            title_text="yw1 [mm]", row=2, col=col, **_least_span(map_yw1, amplitude["yw1"])
        )
    if spectrum is not None:  # (the last trace: the others keep their default colours)
        labels = spectrum_labels(spectrum)
        figure.add_trace(
            go.Scatter(
                x=[label["frequency"] for label in labels],
                y=[label["power"] for label in labels],
                text=[label["text"] for label in labels],
                mode="text",
                name="harmonics",
                textposition="top center",
                cliponaxis=False,
                showlegend=False,
                hoverinfo="skip",
            ),
            row=3,
            col=1,
        )
    figure.update_layout(
        title=f"V = {document['speed']:g} m/s: {label}",
        template="plotly_white",
        height=1150,
        showlegend=True,
    )
    return _finish(figure)


def root_locus_figure(document: dict[str, Any]) -> Figure:
    """View 2 from a ``bogie.continuation`` document: the critical eigenvalue pair of the
    Jacobian at the stationary solution, Re against Im, as the speed varies (colour: speed);
    the Hopf point marked."""
    import plotly.graph_objects as go

    points = document["branch_stationary"]
    hopf = document["hopf"]
    speeds = [p["value"] for p in points]
    figure = go.Figure()
    for sign, name in ((1, "critical pair (Im > 0)"), (-1, "its conjugate")):
        figure.add_trace(
            go.Scatter(
                x=[p["critical"][0] for p in points],
                y=[sign * p["critical"][1] for p in points],
                mode="lines+markers",
                name=name,
                marker={
                    "size": 5,
                    "color": speeds,
                    "colorscale": "Viridis",
                    "showscale": sign == 1,
                    "colorbar": {"title": "V [m/s]"},
                },
                line={"color": "#999", "width": 1},
                customdata=speeds,
                hovertemplate="V = %{customdata:.2f} m/s<br>Re = %{x:.4f} 1/s<br>"
                "Im = %{y:.4f} rad/s<extra></extra>",
            )
        )
    if hopf is not None:
        figure.add_trace(
            go.Scatter(
                x=[0.0, 0.0],
                y=[hopf["frequency"], -hopf["frequency"]],
                mode="markers+text",
                name=f"Hopf point A: V = {hopf['value']:.6f} m/s",
                marker={"symbol": "x", "size": 12, "color": "#d62728"},
                text=[f"A ({hopf['value']:.3f} m/s)", ""],
                textposition="middle right",
            )
        )
    figure.add_vline(x=0.0, line={"color": "#444", "width": 1})
    figure.update_layout(
        title="Eigenvalue migration of the stationary solution (root locus)",
        xaxis_title="Re λ [1/s]",
        yaxis_title="Im λ [rad/s]",
        template="plotly_white",
        legend={"orientation": "h", "y": -0.18},
    )
    return _finish(figure)


def _runs(points: list[dict[str, Any]]) -> list[list[dict[str, Any]]]:
    """Consecutive points of equal stability, each run sharing its last point with the next."""
    runs, start = [], 0
    for k in range(1, len(points) + 1):
        if k == len(points) or points[k]["stable"] != points[start]["stable"]:
            runs.append(points[start : min(k + 1, len(points))])
            start = k
    return runs


def branch_figure(document: dict[str, Any]) -> Figure:
    """Views 1 and 3 of a ``bogie.continuation`` document, every branch of the tree: max |yw1|
    against the speed for the zero solution and each periodic branch (stable solid, unstable
    dashed; colour: how the branch was born), the special points with their labels; the limit
    cycles yw1 vs dyw1 along the first branch; and below, the branches' own resultant diagram:
    the cycles' Sigma1 points of yt and the R-images of their Sigma2 points against the speed
    (where a branch is asymmetric the two differ, as in a sweep)."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    figure = make_subplots(
        rows=2,
        cols=2,
        column_widths=[0.62, 0.38],
        row_heights=[0.58, 0.42],
        specs=[[{}, {}], [{"colspan": 2}, None]],
        vertical_spacing=0.12,
        subplot_titles=(
            "bifurcation diagram: max |yw1| vs V",
            "limit cycles: yw1 vs dyw1",
            "the branches' Sigma1 points and R-images of their Sigma2 points",
        ),
    )
    orbits = document["branch_periodic"]
    hopf = document["hopf"]
    speeds = [p["value"] for p in orbits]
    if hopf is not None and speeds:
        low, high = min([*speeds, hopf["value"]]), max([*speeds, hopf["value"]])
        for a, b, dash, name in (
            (low, hopf["value"], "solid", "zero solution, stable"),
            (hopf["value"], high, "dash", "zero solution, unstable"),
        ):
            zero = go.Scatter(
                x=[a, b], y=[0, 0], mode="lines", name=name, line={"color": "#444", "dash": dash}
            )
            figure.add_trace(zero, row=1, col=1)
    for branch in document["branches"]:
        points = [p for p in orbits if p["branch"] == branch["branch"]]
        if not points:
            continue
        colour = BRANCH_COLOURS.get(branch["kind"], OTHER_BRANCH_COLOUR)
        name = f"branch {branch['branch']} ({branch['kind']})"
        width = 1.5 if branch["kind"] == "mirror" else 3.5  # a mirror on top of its original
        for k, run in enumerate(_runs(points)):
            stable = run[0]["stable"]
            figure.add_trace(
                go.Scatter(
                    x=[p["value"] for p in run],
                    y=[p["max_abs_yw1"] * 1e3 for p in run],
                    mode="lines",
                    name=name,
                    legendgroup=name,
                    showlegend=k == 0,
                    line={"color": colour, "dash": "solid" if stable else "dash", "width": width},
                    customdata=[
                        [p["period"], max(abs(complex(*m)) for m in p["multipliers"])] for p in run
                    ],
                    hovertemplate=f"{name}<br>V = %{{x:.4f}} m/s<br>max|yw1| = %{{y:.4f}} mm<br>"
                    "T = %{customdata[0]:.5f} s<br>|multiplier| max = %{customdata[1]:.4f}"
                    f"<br>{'stable' if stable else 'unstable'}<extra></extra>",
                ),
                row=1,
                col=1,
            )
        # The resultant diagram's two colours: Sigma1 and the R-images of Sigma2.
        for section, sign, hue in (
            ("sigma1_yt", 1.0, _COLOURS["up", 1]),
            ("sigma2_yt", -1.0, _COLOURS["up", 2]),
        ):
            xs = [p["value"] for p in points for _ in p[section]]
            ys = [sign * v * 1e3 for p in points for v in p[section]]
            label = "Sigma1" if sign > 0 else "R(Sigma2)"
            figure.add_trace(
                go.Scatter(
                    x=xs,
                    y=ys,
                    mode="markers",
                    name=label,
                    legendgroup=label,
                    showlegend=branch["branch"] == 0,
                    marker={"size": 4, "color": hue, "symbol": "circle" if sign > 0 else "x"},
                    hovertemplate=f"{name}, {label}<br>V = %{{x:.4f}} m/s<br>"
                    "yt = %{y:.5f} mm<extra></extra>",
                ),
                row=2,
                col=1,
            )
    marks = [("A", hopf["value"], 0.0, "Hopf point")] if hopf is not None else []
    marks += [
        (
            p["special"]["label"],
            p["value"],
            p["max_abs_yw1"] * 1e3,
            f"{p['special']['kind']} on branch {p['branch']}, +-{p['special']['precision']:.1e}",
        )
        for p in orbits
        if p["special"] is not None
    ]
    if marks:
        figure.add_trace(
            go.Scatter(
                x=[m[1] for m in marks],
                y=[m[2] for m in marks],
                mode="markers+text",
                text=[m[0] for m in marks],
                textposition="top left",
                marker={"size": 9, "color": "#2ca02c"},
                name="special points",
                customdata=[f"{m[0]}: {m[3]} at {m[1]:.6f} m/s" for m in marks],
                hovertemplate="%{customdata}<extra></extra>",
            ),
            row=1,
            col=1,
        )
    first = [p for p in orbits if p["branch"] == 0]
    if first:
        for index in np.linspace(0, len(first) - 1, min(8, len(first))).round().astype(int):
            p = first[int(index)]
            stability = "stable" if p["stable"] else "unstable"
            figure.add_trace(
                go.Scatter(
                    x=np.asarray(p["orbit_yw1"]) * 1e3,
                    y=p["orbit_dyw1"],
                    mode="lines",
                    name=f"V = {p['value']:.2f} m/s ({stability})",
                    line={"width": 1, "dash": "solid" if p["stable"] else "dash"},
                ),
                row=1,
                col=2,
            )
    figure.update_xaxes(title_text="speed V [m/s]", row=1, col=1)
    figure.update_yaxes(title_text="max |yw1| [mm]", row=1, col=1)
    figure.update_xaxes(title_text="yw1 [mm]", row=1, col=2)
    figure.update_yaxes(title_text="dyw1 [m/s]", row=1, col=2)
    figure.update_xaxes(title_text="speed V [m/s]", row=2, col=1)
    figure.update_yaxes(title_text="yt [mm]", row=2, col=1)
    figure.update_layout(
        title="Continuation of the hunting cycles from the Hopf point",
        template="plotly_white",
        height=900,
    )
    return _finish(figure)


def cycles_figure(document: dict[str, Any], low: float, high: float, count: int = 8) -> Figure:
    """The limit cycles yw1 vs dyw1 of the first branch (the symmetric cycles from the Hopf
    point) with speeds in ``[low, high]``: up to ``count`` of them spread along the branch,
    its special points (C, G, F) always among them; stable solid, unstable dashed."""
    import plotly.graph_objects as go

    points = [
        p for p in document["branch_periodic"] if p["branch"] == 0 and low <= p["value"] <= high
    ]
    special = [k for k, p in enumerate(points) if p["special"] is not None]
    spread = np.linspace(0, len(points) - 1, min(count, len(points))).round().astype(int)
    chosen = sorted({*special, *(int(k) for k in spread)})
    figure = go.Figure()
    for k in chosen:
        p = points[k]
        label = f" {p['special']['label']}" if p["special"] is not None else ""
        stability = "stable" if p["stable"] else "unstable"
        figure.add_trace(
            go.Scatter(
                x=np.asarray(p["orbit_yw1"]) * 1e3,
                y=p["orbit_dyw1"],
                mode="lines",
                name=f"{k}: V = {p['value']:.3f} m/s{label} ({stability}), "
                f"max|yw1| {p['max_abs_yw1'] * 1e3:.3f} mm",
                line={"width": 2 if label else 1, "dash": "solid" if p["stable"] else "dash"},
            )
        )
    figure.update_layout(
        title=f"Limit cycles of the first branch, {low:.1f}-{high:.1f} m/s "
        "(in the order of the branch)",
        xaxis_title="yw1 [mm]",
        yaxis_title="dyw1 [m/s]",
        template="plotly_white",
    )
    return _finish(figure)


def orbit_measure(point: dict[str, Any], measure: str) -> float | None:
    """A continuation point's value of one of OVERLAY_MEASURES (mm, or s for the period;
    None where it has none, e.g. no Sigma1 crossing): a component on Sigma1 at the crossing of
    largest yt (the frame's turn), max |yw1| over the orbit, or the period."""
    if measure == "period":
        return float(point["period"])
    if measure == "max_abs_yw1":
        return float(point["max_abs_yw1"]) * 1e3
    turns = point.get("sigma1_yt") or []
    values = point.get(f"sigma1_{measure}") or []
    if not turns or len(values) != len(turns):
        return None
    value = values[int(np.argmax(turns))]
    return None if value is None or not np.isfinite(value) else float(value) * 1e3


def overlay_figure(
    result: SweepResult, document: dict[str, Any], measure: str = "yt", direction: str = "up"
) -> Figure:
    """View 12: a sweep and a continuation (a ``bogie.continuation`` document) in one picture,
    in one of OVERLAY_MEASURES: the sweep's points of ``direction`` in the resultant diagram's
    colours (a component: Sigma1 and the R-images of Sigma2; otherwise max |yw1| over the
    recording or the period of periodic motion) under the branches in OVERLAY_BRANCH_COLOUR,
    stable solid and unstable dashed. Where a branch is stable, a sweep on the same bogie
    lies on it."""
    import plotly.graph_objects as go

    if measure not in OVERLAY_MEASURES:
        raise ValueError(f"measure is one of {', '.join(OVERLAY_MEASURES)}; got {measure!r}")
    records = result.direction(direction)
    figure = go.Figure()
    if measure in ("yt", "yw1"):
        column = result.components.index(measure)
        for section in (1, 2):
            speeds, values, labels = _section_values(records, column, section)
            figure.add_trace(
                go.Scattergl(
                    x=speeds,
                    y=values,
                    mode="markers",
                    name=f"sweep {direction}: {'Σ1' if section == 1 else 'R(Σ2)'}",
                    customdata=labels,
                    marker={"size": 3, "color": _COLOURS[(direction, section)]},
                )
            )
    else:
        column = result.components.index("yw1")
        kept = [
            (r.value, r.period if measure == "period" else float(r.amplitudes[column]) * 1e3)
            for r in records
        ]
        kept = [(v, y) for v, y in kept if y is not None and np.isfinite(y)]
        figure.add_trace(
            go.Scattergl(
                x=[v for v, _ in kept],
                y=[y for _, y in kept],
                mode="markers",
                name=f"sweep {direction}",
                marker={"size": 4, "color": _COLOURS[(direction, 1)]},
            )
        )
    orbits = document["branch_periodic"]
    for branch in document["branches"]:
        name = f"branch {branch['branch']} ({branch['kind']})"
        points = [p for p in orbits if p["branch"] == branch["branch"]]
        for k, run in enumerate(_runs(points)):
            stable = run[0]["stable"]
            figure.add_trace(
                go.Scatter(
                    x=[p["value"] for p in run],
                    y=[orbit_measure(p, measure) for p in run],
                    mode="lines",
                    name=name,
                    legendgroup=name,
                    showlegend=k == 0,
                    line={
                        "color": OVERLAY_BRANCH_COLOUR,
                        "dash": "solid" if stable else "dash",
                        "width": 1.5 if branch["kind"] == "mirror" else 2.5,
                    },
                )
            )
    figure.update_layout(
        title="Sweep and continuation",
        xaxis_title="V [m/s]",
        yaxis_title=OVERLAY_MEASURES[measure],
        height=520,
    )
    return _finish(figure)


def save_png(figure: Figure, path: Any, width: int = 1100, height: int | None = None) -> None:
    """``figure`` as a PNG picture, drawn by Debian's chromium through Playwright (both test
    dependencies: this is for the documentation scripts)."""
    import shutil
    import tempfile
    from pathlib import Path

    from playwright.sync_api import sync_playwright

    height = height or int(figure.layout.height or 600)
    figure.update_layout(width=width, height=height)
    chromium = shutil.which("chromium") or "/usr/bin/chromium"
    with tempfile.TemporaryDirectory() as folder, sync_playwright() as playwright:
        page_file = Path(folder) / "figure.html"
        page_file.write_text(to_html(figure), encoding="utf-8")
        browser = playwright.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        view = browser.new_page(viewport={"width": width + 40, "height": height + 40})
        view.goto(page_file.as_uri())
        view.wait_for_function("document.querySelectorAll('.plotly-graph-div').length > 0")
        view.locator(".plotly-graph-div").first.screenshot(path=str(path))
        browser.close()


def sections_figure(result: SweepResult, component: str = "yt") -> Figure:
    """View 4: the Σ1 diagram and the Σ2 diagram (its points as they are, not mirrored) of
    ``component`` against the speed, one row per sweep direction."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    column = result.components.index(component)
    peak = _peak_mm(result.records, column)
    directions = [d for d in ("up", "down") if result.direction(d)]
    figure = make_subplots(
        rows=len(directions),
        cols=2,
        shared_xaxes=True,
        vertical_spacing=0.1,
        subplot_titles=[f"{d} sweep: {s}" for d in directions for s in ("Σ1", "Σ2")],
    )
    for row, direction in enumerate(directions, start=1):
        records = result.direction(direction)
        for col, section in ((1, 1), (2, 2)):
            points = [
                (r.value, v * 1e3)
                for r in records
                for v in (r.section1 if section == 1 else r.section2)[:, column]
            ]
            figure.add_trace(
                go.Scattergl(
                    x=[p[0] for p in points],
                    y=[p[1] for p in points],
                    mode="markers",
                    name=f"{direction}: Σ{section}",
                    marker={"size": 3, "color": _COLOURS[(direction, section)]},
                ),
                row=row,
                col=col,
            )
            figure.update_yaxes(
                title_text=f"{component} [mm]",
                row=row,
                col=col,
                **_least_span([p[1] for p in points], peak),
            )
    for col in (1, 2):
        figure.update_xaxes(title_text="speed V [m/s]", row=len(directions), col=col)
    figure.update_layout(
        title="Σ1 and Σ2 diagrams", template="plotly_white", height=330 * len(directions) + 120
    )
    return _finish(figure)
