// The dashboard's views as Plotly figures ({data, layout}), built from the service's records:
// pure functions, no DOM. Units: the service gives metres; the views show millimetres.
// Conventions as in bogie/studies/figures.py: Sigma1 points and the R-images (y -> -y) of
// the Sigma2 points in two colours per direction; they coincide where the motion is symmetric.

export const COLOURS = {
  "up-1": "#1f77b4", "up-2": "#ff7f0e", "down-1": "#2ca02c", "down-2": "#d62728",
};
const MM = 1e3;
const base = { template: "plotly_white", hovermode: "closest", margin: { t: 40, r: 20 } };

export function byDirection(records, direction) {
  return records.filter((r) => r.direction === direction).sort((a, b) => a.index - b.index);
}

// Speeds, values [mm] and labels of one section's points; mirrored: the R-image.
export function sectionPoints(records, section, component, mirrored) {
  const x = [], y = [], text = [], index = [];
  for (const record of records) {
    const values = record[section === 1 ? "sigma1" : "sigma2"][component] || [];
    const sign = section === 2 && mirrored ? -MM : MM;
    for (const value of values) {
      x.push(record.speed);
      y.push(sign * value);
      text.push(record.classification.label);
      index.push(record.index);
    }
  }
  return { x, y, text, index };
}

function trace(points, name, colour, direction) {
  return {
    type: "scattergl", mode: "markers", name, x: points.x, y: points.y, text: points.text,
    customdata: points.index.map((i) => [direction, i]),
    marker: { size: 4, color: colour },
    hovertemplate: `${name}<br>V = %{x:.3f} m/s<br>%{y:.4f} mm<br>%{text}<extra></extra>`,
  };
}

const speedAxis = { title: { text: "speed V [m/s]" } };

// View 5: Sigma1 and R(Sigma2) of one direction.
export function resultantFigure(records, direction, component = "yt") {
  const shown = byDirection(records, direction);
  return {
    data: [1, 2].map((section) => trace(sectionPoints(shown, section, component, true),
      `${direction}: ${section === 1 ? "Σ1" : "R(Σ2)"}`, COLOURS[`${direction}-${section}`],
      direction)),
    layout: { ...base, title: { text: `Resultant bifurcation diagram, ${direction} sweep` },
      xaxis: speedAxis, yaxis: { title: { text: `${component} [mm]` } }, height: 380 },
  };
}

// View 6: the up and the down sweep overlaid.
export function hysteresisFigure(records, component = "yt") {
  const data = [];
  for (const direction of ["up", "down"]) {
    const shown = byDirection(records, direction);
    for (const section of [1, 2]) {
      data.push(trace(sectionPoints(shown, section, component, true),
        `${direction}: ${section === 1 ? "Σ1" : "R(Σ2)"}`, COLOURS[`${direction}-${section}`],
        direction));
    }
  }
  return {
    data,
    layout: { ...base, title: { text: "Hysteresis: up and down sweeps overlaid" },
      xaxis: speedAxis, yaxis: { title: { text: `${component} [mm]` } }, height: 380 },
  };
}

// View 4: the Sigma1 diagram and the Sigma2 diagram (as they are, not mirrored).
export function sectionsFigure(records, component = "yt") {
  const data = [];
  for (const direction of ["up", "down"]) {
    const shown = byDirection(records, direction);
    for (const section of [1, 2]) {
      const t = trace(sectionPoints(shown, section, component, false),
        `${direction}: Σ${section}`, COLOURS[`${direction}-${section}`], direction);
      if (section === 2) { t.xaxis = "x2"; t.yaxis = "y2"; }
      data.push(t);
    }
  }
  return {
    data,
    layout: { ...base, title: { text: "Σ1 diagram and Σ2 diagram" }, height: 360,
      grid: { rows: 1, columns: 2, pattern: "independent" },
      xaxis: speedAxis, xaxis2: speedAxis,
      yaxis: { title: { text: `${component} on Σ1 [mm]` } },
      yaxis2: { title: { text: `${component} on Σ2 [mm]` } } },
  };
}

// Contiguous speed ranges of one classification label, per direction, in path order.
export function classificationRanges(records) {
  const ranges = [];
  for (const direction of ["up", "down"]) {
    let current = null;
    for (const record of byDirection(records, direction)) {
      const label = record.classification.label;
      if (current && current.label === label) {
        current.to = record.speed;
      } else {
        current = { direction, from: record.speed, to: record.speed, label };
        ranges.push(current);
      }
    }
  }
  return ranges;
}

const scale = (values) => (values || []).map((v) => v * MM);

// The shown unit of a state component (lengths in mm, angles in mrad; d...: per second).
export function unitOf(name) {
  const angle = /^d?p[sh]/.test(name);
  return (angle ? "mrad" : "mm") + (name.startsWith("d") ? "/s" : "");
}

// Views 7 to 11 from a bogie.analysis document.
export function analysisFigures(analysis, component = "yt") {
  const trajectory = analysis.trajectory;
  const title = (text) => ({ text });
  const figures = {
    phase: {
      data: [{ type: "scattergl", mode: "lines", name: "trajectory", x: scale(trajectory.yw1),
        y: scale(trajectory.yt), line: { width: 1, color: "#1f77b4" } }],
      layout: { ...base, title: title("Phase trajectory: yt vs yw1"), height: 340,
        xaxis: { title: title("yw1 [mm]") }, yaxis: { title: title("yt [mm]") } },
    },
    poincare: {
      data: [1, 2].map((section) => ({
        type: "scattergl", mode: "markers", name: `Σ${section}`,
        x: scale(analysis[`sigma${section}`].yt), y: scale(analysis[`sigma${section}`].yw1),
        marker: { size: 6, color: COLOURS[`up-${section}`] },
        xaxis: section === 1 ? "x" : "x2", yaxis: section === 1 ? "y" : "y2" })),
      layout: { ...base, title: title("Poincaré maps on Σ1 and Σ2: (yt, yw1)"), height: 340,
        grid: { rows: 1, columns: 2, pattern: "independent" },
        xaxis: { title: title("yt [mm] on Σ1"), tickformat: ".3f" },
        xaxis2: { title: title("yt [mm] on Σ2"), tickformat: ".3f" },
        yaxis: { title: title("yw1 [mm]"), tickformat: ".3f" },
        yaxis2: { title: title("yw1 [mm]"), tickformat: ".3f" } },
    },
    series: {
      data: [{ type: "scattergl", mode: "lines", name: component, x: trajectory.t,
        y: scale(trajectory[component]), line: { width: 1, color: "#1f77b4" } }],
      layout: { ...base, title: title(`Time series: ${component}(t)`), height: 300,
        xaxis: { title: title("t [s]") }, yaxis: { title: title(`${component} [${unitOf(component)}]`) } },
    },
  };
  const spectrum = analysis.spectrum;
  if (spectrum) {
    const peaks = spectrum.peaks || [];
    const f0 = spectrum.base_frequency;
    figures.spectrum = {
      data: [
        { type: "scatter", mode: "lines", name: "PSD", x: spectrum.frequency, y: spectrum.power,
          line: { width: 1, color: "#444" } },
        { type: "scatter", mode: "markers+text", name: "peaks", x: peaks.map((p) => p.frequency),
          y: peaks.map((p) => p.power), marker: { color: "#d62728", size: 7 },
          text: peaks.map((p) => (p.harmonic === 1 ? "f0" : p.harmonic ? `${p.harmonic}f0`
            : `${p.frequency.toFixed(2)} Hz`)),
          textposition: "top center" },
      ],
      layout: { ...base, height: 340,
        title: title(`Power spectrum of ${spectrum.component}` +
          (f0 ? `: f0 = ${f0.toFixed(3)} Hz` : "")),
        xaxis: { title: title("frequency [Hz]"), range: [0, 40] },
        yaxis: { title: title("PSD [m²/Hz]"), type: "log" } },
    };
  }
  const lyapunov = analysis.lyapunov;
  if (lyapunov) {
    figures.lyapunov = {
      data: lyapunov.exponents.map((value, k) => ({
        type: "scatter", mode: "lines", x: lyapunov.times,
        y: lyapunov.running.map((row) => row[k]),
        name: `λ${k + 1} = ${value >= 0 ? "+" : ""}${value.toFixed(4)} ± ${lyapunov.error[k].toFixed(4)}`,
      })),
      layout: { ...base, title: title("Lyapunov exponents: running estimates"), height: 340,
        xaxis: { title: title("time [s]") }, yaxis: { title: title("λ [1/s]") } },
    };
  }
  return figures;
}
