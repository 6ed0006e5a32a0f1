// The dashboard's views as Plotly figures ({data, layout}), built from the service's records:
// pure functions, no DOM. Units: the service gives metres; the views show millimetres. The
// views are numbered ("View N") as in docs/figures.md.
// Conventions as in bogie/studies/figures.py, from the same declaration (figure_style.js,
// generated from bogie/studies/figure_style.py): Sigma1 points and the R-images (y -> -y) of
// the Sigma2 points in two colours per direction (they coincide where the motion is
// symmetric), one number format on every axis, a least span on the axes of section maps.

import {
  ATTRACTOR_COLOURS, ATTRACTOR_SYMBOLS, AXIS_NUMBERS, BRANCH_COLOURS, CHANGES, COLOURS,
  LABEL_SPACING, MAP_MARKERS, MAX_LABELS, MIN_SPAN_FLOOR, MIN_SPAN_FRACTION, OTHER_BRANCH_COLOUR, OVERLAY_BRANCH_COLOUR, OVERLAY_MEASURES,
  SPECTRUM_RANGE, SPEED_NAMES,
} from "./figure_style.js";

export { COLOURS };
const MM = 1e3;
// (A template's xaxis and yaxis apply to every x and y axis of a figure.)
const base = { template: { layout: { xaxis: AXIS_NUMBERS, yaxis: AXIS_NUMBERS } },
  hovermode: "closest", margin: { t: 40, r: 20 } };

// The least span [shown unit] of a section map's axis for a component whose attractor reaches
// `amplitude` (largest |value|, same unit; null or NaN: unknown): figure_style.minimum_span,
// line for line (Number.isFinite is false for null and undefined too); tests/frontend/
// test_views.py checks the two agree exactly.
export function minimumSpan(amplitude) {
  if (!Number.isFinite(amplitude)) return MIN_SPAN_FLOOR;
  return Math.max(MIN_SPAN_FRACTION * Math.abs(amplitude), MIN_SPAN_FLOOR);
}

// [low, high] of a section map's axis showing `values`, centred on them and minimumSpan wide
// where they spread less; null (autoscale) where they spread more or there are none:
// figure_style.section_axis_range.
export function sectionAxisRange(values, amplitude) {
  let low = Infinity, high = -Infinity;
  for (const v of values) {
    if (Number.isFinite(v)) { low = Math.min(low, v); high = Math.max(high, v); }
  }
  if (low > high) return null;
  const span = minimumSpan(amplitude);
  if (high - low >= span) return null;
  const centre = 0.5 * (low + high);
  return [centre - 0.5 * span, centre + 0.5 * span];
}

// An axis of a section map: a fixed range where the values spread less than the least span.
function leastSpan(axis, values, amplitude) {
  const range = sectionAxisRange(values, amplitude);
  return range ? { ...axis, range, autorange: false } : axis;
}

// A figure with nothing to draw yet shows no axes (Plotly's would read -1 to 6) but says so,
// keeping its title; a figure with points is returned as it is.
export function withoutFakeAxes(figure, text = "nothing to show yet") {
  const empty = figure.data.every((t) => !(t.x || []).some((v) => v !== null && v !== undefined));
  if (!empty) return figure;
  const hidden = { visible: false };
  return { data: figure.data, layout: { ...figure.layout, xaxis: hidden, yaxis: hidden,
    xaxis2: hidden, yaxis2: hidden, showlegend: false,
    annotations: [{ text, showarrow: false, xref: "paper", yref: "paper", x: 0.5, y: 0.5,
      font: { size: 14, color: "#777" } }] } };
}

// The largest amplitude [mm] of `component` over sweep records (those that have one).
export function peakAmplitude(records, component) {
  return records.reduce((m, r) => {
    const value = r.amplitude ? r.amplitude[component] : null;
    return Number.isFinite(value) ? Math.max(m, Math.abs(value) * MM) : m;
  }, 0);
}

const allValues = (traces) => traces.flatMap((t) => t.y);

// One direction's records in path order: by grid index, the refined ones (bisection points
// with the index of the grid speed before them) in speed order along the path.
export function byDirection(records, direction) {
  const sign = direction === "up" ? 1 : -1;
  return records.filter((r) => r.direction === direction)
    .sort((a, b) => a.index - b.index || sign * (a.speed - b.speed));
}

// Speeds, values [mm] and labels of one section's points; mirrored: the R-image.
export function sectionPoints(records, section, component, mirrored) {
  const x = [], y = [], text = [], index = [];  // index: the record's speed (unique per path)
  for (const record of records) {
    const values = record[section === 1 ? "sigma1" : "sigma2"][component] || [];
    const sign = section === 2 && mirrored ? -MM : MM;
    for (const value of values) {
      x.push(record.speed);
      y.push(sign * value);
      text.push(record.classification.label);
      index.push(record.speed);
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

// What changed between two classifications, in the classifier's words (CHANGES), or null:
// bogie.dynamics.classify.describe_change, line for line (tests/frontend/test_views.py checks
// the two agree).
export function changeLabel(previous, current, jumpTol = CHANGES.amplitude_jump) {
  const labels = [];
  if (previous.kind !== current.kind) {
    labels.push(CHANGES.kind[`${previous.kind}->${current.kind}`]
      ?? `${previous.kind} -> ${current.kind}`);
  } else if (current.kind === "periodic" && previous.points && current.points) {
    const [a1, a2] = previous.points, [b1, b2] = current.points;
    if (b1 === 2 * a1 && b2 === 2 * a2) labels.push(`${CHANGES.period.doubling} ${a1} -> ${b1}`);
    else if (a1 === 2 * b1 && a2 === 2 * b2) labels.push(`${CHANGES.period.halving} ${a1} -> ${b1}`);
    else if (a1 !== b1 || a2 !== b2) labels.push(`${CHANGES.period.other} ${a1}/${a2} -> ${b1}/${b2}`);
  }
  if (previous.symmetric !== null && current.symmetric !== null
    && previous.symmetric !== current.symmetric
    && previous.kind !== "stationary" && current.kind !== "stationary") {
    labels.push(CHANGES.symmetry[previous.symmetric ? "lost" : "found"]);
  }
  if (previous.kind === current.kind && ["periodic", "irregular"].includes(current.kind)
    && !labels.length) {
    const larger = Math.max(previous.amplitude, current.amplitude);
    if (larger > 0 && Math.abs(current.amplitude - previous.amplitude) > jumpTol * larger) {
      labels.push(CHANGES.amplitude);
    }
  }
  return labels.length ? labels.join("; ") : null;
}

// Where the motion changes between neighbouring speeds (candidate bifurcations), as the core's
// transitions (bogie.dynamics.classify.find_transitions) name them.
export function transitions(records) {
  const found = [];
  for (let k = 1; k < records.length; k++) {
    const before = records[k - 1], after = records[k];
    const label = changeLabel(before.classification, after.classification);
    if (label !== null) {
      found.push({ speed: 0.5 * (before.speed + after.speed), label,
        text: `${before.speed} → ${after.speed} m/s: ${label}` });
    }
  }
  return found;
}

// View 5: Sigma1 and R(Sigma2) of one direction, the classification changes marked on top.
export function resultantFigure(records, direction, component = "yt") {
  const shown = byDirection(records, direction);
  const data = [1, 2].map((section) => trace(sectionPoints(shown, section, component, true),
    `${direction}: ${section === 1 ? "Σ1" : "R(Σ2)"}`, COLOURS[`${direction}-${section}`],
    direction));
  // (reduce, not Math.max(...): a long sweep has more points than a call has arguments)
  const top = data.reduce((m, t) => t.y.reduce((a, v) => Math.max(a, v), m), 0) * 1.1;
  const changes = transitions(shown);
  data.push({ type: "scatter", mode: "markers", name: "classification changes",
    x: changes.map((c) => c.speed), y: changes.map(() => top), text: changes.map((c) => c.text),
    marker: { symbol: "triangle-down", size: 9, color: "#555" },
    hovertemplate: "%{text}<extra></extra>" });
  const yaxis = leastSpan({ title: { text: `${component} [mm]` } }, allValues(data),
    peakAmplitude(shown, component));
  return {
    data,
    layout: { ...base, title: { text: `Resultant bifurcation diagram, ${direction} sweep` },
      xaxis: speedAxis, yaxis, height: 380 },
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
  const yaxis = leastSpan({ title: { text: `${component} [mm]` } }, allValues(data),
    peakAmplitude(records, component));
  return {
    data,
    layout: { ...base, title: { text: "Hysteresis: up and down sweeps overlaid" },
      xaxis: speedAxis, yaxis, height: 380 },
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
  const peak = peakAmplitude(records, component);
  const onSection = (section) => allValues(data.filter((t) => (t.yaxis === "y2")
    === (section === 2)));
  return {
    data,
    layout: { ...base, title: { text: "Σ1 diagram and Σ2 diagram" }, height: 360,
      grid: { rows: 1, columns: 2, pattern: "independent" },
      xaxis: speedAxis, xaxis2: speedAxis,
      yaxis: leastSpan({ title: { text: `${component} on Σ1 [mm]` } }, onSection(1), peak),
      yaxis2: leastSpan({ title: { text: `${component} on Σ2 [mm]` } }, onSection(2), peak) },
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
  const amplitude = (name) => (analysis.amplitude && Number.isFinite(analysis.amplitude[name])
    ? analysis.amplitude[name] * MM : null);
  const mapAxis = (text, section, name) => leastSpan({ title: title(text) },
    scale(analysis[`sigma${section}`][name]), amplitude(name));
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
        xaxis: mapAxis("yt [mm] on Σ1", 1, "yt"), xaxis2: mapAxis("yt [mm] on Σ2", 2, "yt"),
        yaxis: mapAxis("yw1 [mm]", 1, "yw1"), yaxis2: mapAxis("yw1 [mm]", 2, "yw1") },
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
    const labels = spectrumLabels(spectrum);
    figures.spectrum = {
      data: [
        { type: "scatter", mode: "lines", name: "PSD", x: spectrum.frequency, y: spectrum.power,
          line: { width: 1, color: "#444" } },
        { type: "scatter", mode: "markers", name: "peaks", x: peaks.map((p) => p.frequency),
          y: peaks.map((p) => p.power), marker: { color: "#d62728", size: 7 },
          hovertemplate: "%{x:.4f} Hz<br>%{y:.3g}<extra></extra>" },
        { type: "scatter", mode: "text", name: "harmonics", x: labels.map((l) => l.frequency),
          y: labels.map((l) => l.power), text: labels.map((l) => l.text),
          textposition: "top center", cliponaxis: false, showlegend: false, hoverinfo: "skip" },
      ],
      layout: { ...base, height: 340, margin: { ...base.margin, t: 60 },
        title: title(twoLines(spectrumTitle(spectrum))),
        xaxis: { title: title("frequency [Hz]"), range: SPECTRUM_RANGE },
        yaxis: { title: title("PSD [m²/Hz]"), type: "log" } },
    };
  }
  if (analysis.lyapunov) {
    figures.lyapunov = lyapunovFigure(analysis.lyapunov, analysis.lyapunov_check);
  }
  return figures;
}

// The frequency [Hz] of a spectrum's highest peak (null: no peak); a document written before
// its dominant_frequency entry: its strongest peak's. figure_style.dominant_frequency.
export function dominantFrequency(spectrum) {
  if (Number.isFinite(spectrum.dominant_frequency)) return spectrum.dominant_frequency;
  const peaks = spectrum.peaks || [];
  if (!peaks.length) return null;
  return peaks.reduce((a, b) => (b.power > a.power ? b : a)).frequency;
}

// The labels of a spectrum on a frequency axis over `range` [Hz]: none on a broadband
// spectrum; else its harmonic peaks inside the range, the strongest first, each kept if at
// least LABEL_SPACING of the range from every label kept before it, MAX_LABELS at most; in
// order of frequency. figure_style.spectrum_labels, line for line (tests/frontend/
// test_views.py checks the two agree).
export function spectrumLabels(spectrum, range = SPECTRUM_RANGE) {
  if (spectrum.broadband ?? true) return [];
  const [low, high] = range;
  const gap = LABEL_SPACING * (high - low);
  const harmonics = (spectrum.peaks || [])
    .filter((p) => p.harmonic && low <= p.frequency && p.frequency <= high);
  const kept = [];
  for (const peak of [...harmonics].sort((a, b) => b.power - a.power)) {
    if (kept.length === MAX_LABELS) break;
    if (kept.every((other) => Math.abs(peak.frequency - other.frequency) >= gap)) kept.push(peak);
  }
  return kept.sort((a, b) => a.frequency - b.frequency).map((p) => ({
    frequency: p.frequency, power: p.power, text: p.harmonic === 1 ? "f0" : `${p.harmonic}f0`,
  }));
}

// View 8's title: the component, the dominant frequency (the highest peak), and what the
// spectrum is: a line spectrum with its base frequency f0, or broadband.
// figures.spectrum_title, capitalised.
export function spectrumTitle(spectrum) {
  let text = `Power spectrum of ${spectrum.component}`;
  const dominant = dominantFrequency(spectrum);
  if (dominant === null) return text;
  text += `: dominant ${dominant.toFixed(3)} Hz`;
  if (spectrum.broadband) return `${text}, broadband`;
  const f0 = spectrum.base_frequency;
  return text + (f0 ? `, line spectrum, f0 = ${f0.toFixed(3)} Hz` : "");
}

// A long title on two lines, broken after its first comma: a plot of half the page's width
// shows no more than one line's worth of it.
export function twoLines(text) {
  return text.replace(", ", ",<br>");
}

// View 9: the running estimates of the Lyapunov exponents against the elapsed time, their
// final values and errors in the legend; `check` (the largest from two trajectories) dotted.
// From the "lyapunov" entry of a bogie.analysis or bogie.lyapunov document; `motion`: the
// label of the motion they were averaged on, named in the title.
export function lyapunovFigure(lyapunov, check = null, motion = null) {
  const signed = (value) => `${value >= 0 ? "+" : ""}${value.toFixed(4)}`;
  const data = lyapunov.exponents.map((value, k) => ({
    type: "scatter", mode: "lines", x: lyapunov.times, y: lyapunov.running.map((row) => row[k]),
    name: `λ${k + 1} = ${signed(value)} ± ${lyapunov.error[k].toFixed(4)}`,
  }));
  if (check) {
    data.push({ type: "scatter", mode: "lines", x: check.times,
      y: check.running.map((row) => row[0]), line: { dash: "dot" },
      name: `λ1 (two trajectories) = ${signed(check.exponents[0])}` });
  }
  return {
    data,
    layout: { ...base, height: 340,
      title: { text: `Lyapunov exponents: running estimates${motion ? ` (${motion})` : ""}` },
      xaxis: { title: { text: "time [s]" } }, yaxis: { title: { text: "λ [1/s]" } } },
  };
}

// A calibration's evaluations as they come (records of type "evaluation"): the cost (the sum
// of the squared residuals, the prior's included; log axis) and each target's weighted
// relative residual against the evaluation's number; failed evaluations (given a large
// residual by the optimiser) marked by crosses at their cost.
export function calibrationFigure(records) {
  const evaluations = records.filter((r) => r.type === "evaluation");
  const fine = evaluations.filter((e) => !e.failure);
  const failed = evaluations.filter((e) => e.failure);
  const keys = [...new Set(fine.flatMap((e) => Object.keys(e.residuals || {})))];
  const data = [{ type: "scatter", mode: "lines+markers", name: "cost", x: fine.map((e) => e.index),
    y: fine.map((e) => e.cost), text: fine.map((e) => e.purpose), marker: { size: 5 },
    line: { color: "#444", width: 1 },
    hovertemplate: "evaluation %{x} (%{text})<br>cost %{y:.6g}<extra></extra>" }];
  if (failed.length) {
    data.push({ type: "scatter", mode: "markers", name: "failed", x: failed.map((e) => e.index),
      y: failed.map((e) => e.cost), text: failed.map((e) => e.failure),
      marker: { symbol: "x", color: "#d62728", size: 8 },
      hovertemplate: "evaluation %{x} failed: %{text}<extra></extra>" });
  }
  for (const key of keys) {
    data.push({ type: "scatter", mode: "lines+markers", name: key, xaxis: "x2", yaxis: "y2",
      x: fine.map((e) => e.index), y: fine.map((e) => (e.residuals || {})[key] ?? null),
      marker: { size: 4 }, line: { width: 1 } });
  }
  return {
    data,
    layout: { ...base, title: { text: `Calibration: ${evaluations.length} evaluations` },
      height: 520, grid: { rows: 2, columns: 1, pattern: "independent" },
      xaxis: { title: { text: "evaluation" } }, xaxis2: { title: { text: "evaluation" } },
      yaxis: { title: { text: "cost [1]" }, type: "log" },
      yaxis2: { title: { text: "weighted residual [1]" }, zeroline: true } },
  };
}


// A calibration document's sensitivities d ln(quantity) / d ln(parameter) at the fit, a
// target a row and an unknown a column (red: the quantity grows with the parameter).
export function sensitivityFigure(document) {
  const { targets, unknowns, matrix } = document.sensitivity;
  const top = matrix.flat().reduce((a, v) => Math.max(a, Math.abs(v)), 0) || 1;
  return {
    data: [{ type: "heatmap", x: unknowns, y: targets, z: matrix, zmin: -top, zmax: top,
      colorscale: "RdBu", reversescale: true,
      colorbar: { title: { text: "d ln q / d ln p" } },
      hovertemplate: "d ln %{y} / d ln %{x} = %{z:.4g}<extra></extra>" }],
    layout: { ...base, title: { text: "Sensitivities of the targets at the fit" },
      height: 240 + 28 * targets.length, margin: { l: 200, t: 40, r: 20 },
      yaxis: { autorange: "reversed" } },
  };
}

// Consecutive points of equal stability, each run sharing its last point with the next.
export function stabilityRuns(points) {
  const runs = [];
  let start = 0;
  for (let k = 1; k <= points.length; k++) {
    if (k === points.length || points[k].stable !== points[start].stable) {
      runs.push(points.slice(start, Math.min(k + 1, points.length)));
      start = k;
    }
  }
  return runs;
}

// View 1: max |yw1| vs V of the zero solution (stable solid, unstable dashed) and of every
// periodic branch of the tree (stable solid, unstable dashed; colour: how the branch was
// born), with A and the special points marked by the labels the records carry
// (bogie.studies.branches: C, F, D, BP, PD, NS, G). Records: those of a continuation job.
export function branchFigure(records) {
  const hopf = records.find((r) => r.type === "hopf");
  const orbits = records.filter((r) => r.type === "orbit");
  const stationary = records.filter((r) => r.type === "stationary");
  const branches = records.filter((r) => r.type === "branch");
  const data = [];
  const speeds = [...orbits, ...stationary].map((r) => r.value);
  if (hopf && speeds.length) {
    const low = speeds.reduce((a, v) => Math.min(a, v), hopf.value);
    const high = speeds.reduce((a, v) => Math.max(a, v), hopf.value);
    for (const [a, b, dash, name] of [[low, hopf.value, "solid", "zero solution, stable"],
      [hopf.value, high, "dash", "zero solution, unstable"]]) {
      data.push({ type: "scatter", mode: "lines", name, x: [a, b], y: [0, 0],
        line: { color: "#444", dash } });
    }
  }
  for (const branch of branches) {
    const points = orbits.filter((p) => p.branch === branch.branch);
    const colour = BRANCH_COLOURS[branch.kind] || OTHER_BRANCH_COLOUR;
    const name = `branch ${branch.branch} (${branch.kind})`;
    const width = branch.kind === "mirror" ? 1.5 : 3.5;  // a mirror drawn thin on its original
    stabilityRuns(points).forEach((run, k) => {
      const stable = run[0].stable;
      data.push({ type: "scatter", mode: "lines", x: run.map((p) => p.value),
        y: run.map((p) => p.max_abs_yw1 * MM), name, legendgroup: name, showlegend: k === 0,
        line: { color: colour, dash: stable ? "solid" : "dash", width },
        customdata: run.map((p) => p.period),
        hovertemplate: `${name}, ${stable ? "stable" : "unstable"}<br>V = %{x:.4f} m/s<br>` +
          "max|yw1| = %{y:.4f} mm<br>T = %{customdata:.5f} s<extra></extra>" });
    });
  }
  const marks = hopf ? [["A", hopf.value, 0, "Hopf point"]] : [];
  for (const p of orbits) {
    if (p.special) {
      marks.push([p.special.label, p.value, p.max_abs_yw1 * MM,
        `${p.special.kind} on branch ${p.branch}, ±${p.special.precision.toExponential(1)}`]);
    }
  }
  if (marks.length) {
    data.push({ type: "scatter", mode: "markers", name: "special points",
      x: marks.map((m) => m[1]), y: marks.map((m) => m[2]), text: marks.map((m) => m[0]),
      marker: { size: 9, color: "#2ca02c" },
      customdata: marks.map((m) => `${m[0]}: ${m[3]} at ${m[1].toFixed(6)} m/s`),
      hovertemplate: "%{customdata}<extra></extra>" });
  }
  const height = 420;
  return {
    data,
    layout: { ...base, title: { text: "Continuation: max |yw1| vs V" }, height,
      xaxis: speedAxis, yaxis: { title: { text: "max |yw1| [mm]" } },
      annotations: labelPlacement(marks.map((m) => ({ text: m[0], x: m[1], y: m[2] })),
        allPoints(data), { width: 900, height: height - 120 }) },
  };
}

// Every drawn (x, y) of a figure's traces.
function allPoints(data) {
  return data.flatMap((t) => (t.x || []).map((x, k) => [x, (t.y || [])[k]]))
    .filter(([x, y]) => Number.isFinite(x) && Number.isFinite(y));
}

const LABEL = { width: 30, height: 20, rise: 20 };  // a label's box (its frame too), its step up [px]

// The special points' labels as annotations above their points, none over another: in a plot
// area of `size` pixels spanning the `points` drawn (the axes' autorange, so the default
// view), each label takes the lowest place above its point whose box overlaps no label
// placed before it (left to right); a line joins a raised label to its point.
export function labelPlacement(marks, points, size) {
  if (!marks.length) return [];
  const xs = [...points.map((p) => p[0]), ...marks.map((m) => m.x)];
  const ys = [...points.map((p) => p[1]), ...marks.map((m) => m.y)];
  const span = (values) => {
    const low = values.reduce((a, v) => Math.min(a, v), Infinity);
    const high = values.reduce((a, v) => Math.max(a, v), -Infinity);
    return [low, high > low ? high - low : 1];
  };
  const [x0, dx] = span(xs), [y0, dy] = span(ys);
  const placed = [];
  const overlaps = (box) => placed.some((o) => Math.abs(o.px - box.px) < LABEL.width
    && Math.abs(o.py - box.py) < LABEL.height);
  return [...marks].sort((a, b) => a.x - b.x).map((mark) => {
    const px = ((mark.x - x0) / dx) * size.width;
    const base = ((mark.y - y0) / dy) * size.height;  // (pixels up from the bottom)
    let level = 0;
    while (overlaps({ px, py: base + LABEL.rise * (level + 1) })) level += 1;
    placed.push({ px, py: base + LABEL.rise * (level + 1) });
    return { x: mark.x, y: mark.y, text: mark.text, showarrow: true, arrowhead: 0,
      arrowwidth: 1, arrowcolor: "#2ca02c", ax: 0, ay: -LABEL.rise * (level + 1),
      font: { size: 12 }, bgcolor: "rgba(255,255,255,0.8)" };
  });
}


// View 12: a sweep and a continuation in one picture, in one measure: the sweep's points of
// the shown direction (in the resultant diagram's colours) under the continuation's branches
// (dark lines: stable solid, unstable dashed). Where a branch is stable the sweep should lie
// on it. Measures: a component on Sigma1 (the sweep's Sigma1 points and R-images of its
// Sigma2 points; a branch's orbit at its Sigma1 crossing of largest yt, the frame's turn),
// max |yw1| (the sweep's over its recording, a branch's over its orbit) or the period.
export { OVERLAY_MEASURES };

function sweepMeasure(shown, measure, direction) {
  const colour = (section) => COLOURS[`${direction}-${section}`];
  if (measure === "yt" || measure === "yw1") {
    return [1, 2].map((section) => trace(sectionPoints(shown, section, measure, true),
      `sweep ${direction}: ${section === 1 ? "Σ1" : "R(Σ2)"}`, colour(section), direction));
  }
  const kept = shown.filter((r) => Number.isFinite(measure === "period" ? r.period
    : r.amplitude && r.amplitude.yw1));
  const points = { x: kept.map((r) => r.speed), index: kept.map((r) => r.speed),
    y: kept.map((r) => (measure === "period" ? r.period : Math.abs(r.amplitude.yw1) * MM)),
    text: kept.map((r) => r.classification.label) };
  return [trace(points, `sweep ${direction}`, colour(1), direction)];
}

// A continuation point's value of a measure (null: it has none, e.g. no Sigma1 crossing).
export function orbitMeasure(point, measure) {
  if (measure === "period") return point.period;
  if (measure === "max_abs_yw1") return point.max_abs_yw1 * MM;
  const turns = point.sigma1_yt || [];
  if (!turns.length) return null;
  const k = turns.indexOf(turns.reduce((a, v) => Math.max(a, v), -Infinity));
  const values = point[`sigma1_${measure}`];
  return values && Number.isFinite(values[k]) ? values[k] * MM : null;
}

export function overlayFigure(sweepRecords, continuationRecords, measure = "yt",
  direction = "up") {
  const data = sweepMeasure(byDirection(sweepRecords, direction), measure, direction);
  const orbits = continuationRecords.filter((r) => r.type === "orbit");
  for (const branch of continuationRecords.filter((r) => r.type === "branch")) {
    const name = `branch ${branch.branch} (${branch.kind})`;
    const runs = stabilityRuns(orbits.filter((p) => p.branch === branch.branch));
    runs.forEach((run, k) => {
      const stable = run[0].stable;
      data.push({ type: "scatter", mode: "lines", name, legendgroup: name, showlegend: k === 0,
        x: run.map((p) => p.value), y: run.map((p) => orbitMeasure(p, measure)),
        line: { color: OVERLAY_BRANCH_COLOUR, dash: stable ? "solid" : "dash",
          width: branch.kind === "mirror" ? 1.5 : 2.5 },
        hovertemplate: `${name}, ${stable ? "stable" : "unstable"}<br>V = %{x:.4f} m/s<br>` +
          `%{y:.5g}<extra></extra>` });
    });
  }
  return {
    data,
    layout: { ...base, title: { text: "Sweep and continuation" }, height: 420,
      xaxis: speedAxis, yaxis: { title: { text: OVERLAY_MEASURES[measure] } } },
  };
}

// View 2: the critical eigenvalue pair of the zero solution as the speed varies.
export function rootLocusFigure(records) {
  const points = records.filter((r) => r.type === "stationary");
  const hopf = records.find((r) => r.type === "hopf");
  const data = [1, -1].map((sign) => ({
    type: "scatter", mode: "markers+lines", name: sign > 0 ? "critical pair" : "its conjugate",
    x: points.map((p) => p.critical[0]), y: points.map((p) => sign * p.critical[1]),
    text: points.map((p) => `V = ${p.value} m/s`),
    marker: { size: 5, color: points.map((p) => p.value), colorscale: "Viridis",
      showscale: sign > 0, colorbar: { title: { text: "V [m/s]" } } },
    line: { color: "#999", width: 1 },
    hovertemplate: "%{text}<br>Re = %{x:.4f}<br>Im = %{y:.4f} 1/s<extra></extra>" }));
  if (hopf) {
    data.push({ type: "scatter", mode: "markers", name: `Hopf point A: ${hopf.value.toFixed(6)} m/s`,
      x: [0], y: [hopf.frequency], marker: { symbol: "x", size: 12, color: "#d62728" } });
  }
  return {
    data,
    layout: { ...base, title: { text: "Root locus of the zero solution" }, height: 420,
      legend: { orientation: "h", y: -0.25 },
      xaxis: { title: { text: "Re λ [1/s]" }, zeroline: true },
      yaxis: { title: { text: "Im λ [1/s]" } } },
  };
}

// View 3: limit cycles (yw1, dyw1) at up to `count` points spread along the first branch.
export function cyclesFigure(records, count = 8) {
  const orbits = records.filter((r) => r.type === "orbit" && r.orbit_yw1 && r.branch === 0);
  const chosen = [];
  const n = Math.min(count, orbits.length);
  for (let k = 0; k < n; k++) {
    const index = n === 1 ? 0 : Math.round((k * (orbits.length - 1)) / (n - 1));
    if (!chosen.includes(orbits[index])) chosen.push(orbits[index]);
  }
  return {
    data: chosen.map((p) => ({ type: "scatter", mode: "lines",
      name: `V = ${p.value.toFixed(2)} m/s (${p.stable ? "stable" : "unstable"})`,
      x: p.orbit_yw1.map((v) => v * MM), y: p.orbit_dyw1,
      line: { width: 1, dash: p.stable ? "solid" : "dash" } })),
    layout: { ...base, title: { text: "Limit cycles: yw1 vs dyw1" }, height: 420,
      xaxis: { title: { text: "yw1 [mm]" } }, yaxis: { title: { text: "dyw1 [m/s]" } } },
  };
}

// The figure of a study of the "any study" form, from its records so far (null: none has one
// on the page): lyapunov (view 9 of docs/figures.md), calibration (its evaluations).
// View 13, the critical-speed map: V_A, V_C, V_D (and V_G) against the map's parameter, from
// its points in the order of their values (a speed the model lacks at a value: a gap); the
// Hopf curve and the curves of C, D and G (and of the later grazings, G2, ...) continued as
// lines, the generalised Hopf points GH, the double Hopf (HH) and zero-Hopf (ZH) points on the
// Hopf curve, where a curve's orbit
// meets a flange (grazing-fold, ...), where another multiplier of a curve's cycle crosses the
// unit circle (fold-pitchfork, fold-flip, ...), where a curve of D or G turns back in the
// parameter and the cusps of cycles where the curve of C ends marked.
// (the grid's speed of curve c is its record's c_speed, a continued curve's records c_curve)
const MAP_CURVES = Object.fromEntries(Object.entries(SPEED_NAMES)
  .map(([curve, name]) => [`${curve}_speed`, name]));
const CONTINUED = Object.entries(SPEED_NAMES).filter(([curve]) => curve !== "hopf")
  .map(([curve, name]) => [`${curve}_curve`, name]);
// figure_style.marker_label: a marker's fixed label, else its kind's word, else its kind with
// hyphens.
export function markerLabel(marker, record) {
  return marker.label ?? marker.labels[record.kind] ?? record.kind.replaceAll("_", "-");
}
export function mapFigure(records) {
  const points = records.filter((r) => r.type === "map_point")
    .sort((a, b) => a.value - b.value);
  const curve = records.filter((r) => r.type === "hopf_curve");
  const data = [];
  if (curve.length) {
    data.push({ type: "scatter", mode: "lines", name: "V_A (continued)",
      x: curve.map((p) => p.value), y: curve.map((p) => p.hopf_speed),
      hovertemplate: "V_A = %{y:.4f} m/s<br>%{x:.6g}<extra></extra>" });
  }
  // The codimension-2 points, each kind marked and named on the curve it lies on.
  for (const marker of MAP_MARKERS) {
    const marked = records.filter((r) => r.type === marker.type);
    if (marked.length) {
      data.push({ type: "scatter", mode: "markers+text", name: marker.name,
        x: marked.map((p) => p.value), y: marked.map((p) => p[marker.speed]),
        text: marked.map((p) => markerLabel(marker, p)), textposition: marker.position,
        marker: { size: 9, symbol: marker.symbol } });
    }
  }
  // (a curve of each order apart: G, then the later grazings G2, G3, ...)
  for (const [type, speed] of CONTINUED) {
    const continued = records.filter((r) => r.type === type);
    const orders = [...new Set(continued.map((p) => p.order ?? 1))].sort((a, b) => a - b);
    for (const order of orders) {
      const line = continued.filter((p) => (p.order ?? 1) === order);
      const name = `${speed}${order > 1 ? order : ""}`;
      data.push({ type: "scatter", mode: "lines", name: `${name} (continued)`,
        x: line.map((p) => p.value), y: line.map((p) => p.speed),
        hovertemplate: `${name} = %{y:.4f} m/s<br>%{x:.6g}<extra></extra>` });
    }
  }
  data.push(...Object.entries(MAP_CURVES).filter(([key]) => points.some((p) => key in p))
    .map(([key, name]) => ({ type: "scatter", mode: "lines+markers", name,
      x: points.map((p) => p.value), y: points.map((p) => p[key] ?? null),
      hovertemplate: `${name} = %{y:.4f} m/s<br>%{x:.6g}<extra></extra>` })));
  const named = points[0] || curve[0];
  const { parameter, unit } = named || { parameter: "parameter", unit: "" };
  return { data, layout: { ...base, title: { text: `Critical speeds against ${parameter}` },
    xaxis: { title: { text: `${parameter} [${unit}]` }, ...AXIS_NUMBERS },
    yaxis: { title: { text: "speed V [m/s]" }, ...AXIS_NUMBERS }, height: 380 } };
}

// View 14, the attractor map: above, the resultant diagram of the attractors found at each
// speed (each one's points on Σ1 and, mirrored, on Σ2, in the two colours of an up sweep: where
// they coincide it is symmetric; a pair is drawn by its first member, as a sweep meets one),
// each attractor in its own marker; under it, each one's basin fraction (with its standard
// error) in its colour and marker, and the fraction of the starts left unresolved.
export function attractorsFigure(records) {
  const speeds = records.filter((r) => r.type === "speed_attractors");
  const names = [...new Set(speeds.flatMap((r) => r.attractors.map((a) => a.name)))];
  const first = speeds.find((r) => r.attractors.length);
  const kept = first ? Object.keys(first.attractors[0].amplitude) : ["yw1"];
  const column = Math.max(0, kept.indexOf("yw1"));
  const shown = kept[column];
  const [factor, unit] = shown === "yw1" ? [MM, "mm"] : [1, "SI"];
  const symbolOf = (name) => ATTRACTOR_SYMBOLS[names.indexOf(name) % ATTRACTOR_SYMBOLS.length];
  const section = (key, colour, label) => {
    const points = speeds.flatMap((r) => r.attractors.flatMap((a) => a[key].map((p) => ({
      speed: r.speed, value: p[column] * factor, symbol: symbolOf(a.name),
      text: `${a.name}: ${a.label}` }))));
    return { type: "scatter", mode: "markers", name: label, x: points.map((p) => p.speed),
      y: points.map((p) => p.value), text: points.map((p) => p.text),
      marker: { color: colour, size: 6, symbol: points.map((p) => p.symbol),
        line: { width: 0 } },
      hovertemplate: `%{text}<br>V = %{x} m/s<br>${shown} = %{y:.4g} ${unit}<extra>${label}</extra>` };
  };
  const data = [section("section1", COLOURS["up-1"], "Σ1"),
    section("section2", COLOURS["up-2"], "R(Σ2)")];
  names.forEach((name, k) => {
    const found = speeds.flatMap((r) => r.attractors.filter((a) => a.name === name)
      .map((a) => ({ speed: r.speed, ...a })));
    const label = `${name}: ${found[0].label}`;
    const color = ATTRACTOR_COLOURS[k % ATTRACTOR_COLOURS.length];
    data.push({ type: "scatter", mode: "lines+markers", name: label, yaxis: "y2",
      marker: { color, symbol: symbolOf(name) }, line: { color },
      x: found.map((a) => a.speed), y: found.map((a) => a.fraction),
      error_y: { type: "data", array: found.map((a) => a.standard_error), color },
      hovertemplate: `${label}<br>V = %{x} m/s<br>basin %{y:.3f}<extra></extra>` });
  });
  data.push({ type: "scatter", mode: "lines", name: "unresolved", yaxis: "y2",
    line: { dash: "dot", color: OTHER_BRANCH_COLOUR },
    x: speeds.map((r) => r.speed), y: speeds.map((r) => r.unresolved / r.starts) });
  return { data, layout: { ...base, title: { text: "Attractors and their basins" },
    height: 560, legend: { orientation: "h", y: -0.18 },
    xaxis: { title: { text: "speed V [m/s]" }, anchor: "y2", ...AXIS_NUMBERS },
    yaxis: { title: { text: `${shown} on Σ1 and R(Σ2) [${unit}]` }, domain: [0.45, 1],
      ...AXIS_NUMBERS },
    yaxis2: { title: { text: "basin fraction" }, domain: [0, 0.38], range: [0, 1.05] } } };
}

// View 15, a basin image: each cell of the grid in the colour of the attractor it settles on
// (in the order the rows met them; unresolved in the other colour), filling in row by row.
export function basinFigure(records, settings) {
  const attractors = records.filter((r) => r.type === "basin_attractor");
  const rows = records.filter((r) => r.type === "basin_row").sort((a, b) => a.row - b.row);
  const names = attractors.map((a) => a.name);
  const colours = [OTHER_BRANCH_COLOUR,
    ...names.map((_, k) => ATTRACTOR_COLOURS[k % ATTRACTOR_COLOURS.length])];
  const count = colours.length;
  const colorscale = colours.flatMap((colour, k) => [[k / count, colour], [(k + 1) / count, colour]]);
  const labels = Object.fromEntries(attractors.map((a) => [a.name, `${a.name}: ${a.label}`]));
  const { x, x_from: xFrom, x_to: xTo, y, resolution } = settings;
  const across = Array.from({ length: resolution },
    (_, k) => xFrom + ((xTo - xFrom) * k) / (resolution - 1));
  return {
    data: [{ type: "heatmap", x: across, y: rows.map((r) => r.y),
      z: rows.map((r) => r.cells.map((cell) => (cell === null ? 0 : names.indexOf(cell) + 1))),
      text: rows.map((r) => r.cells.map((cell) => labels[cell] ?? "unresolved")),
      hovertemplate: "%{text}<br>%{x:.4g}, %{y:.4g}<extra></extra>",
      zmin: -0.5, zmax: count - 0.5, colorscale,
      colorbar: { tickvals: [...Array(count).keys()],
        ticktext: ["unresolved", ...names.map((n) => labels[n])] } }],
    layout: { ...base, title: { text: `Basins of attraction at ${settings.speed} m/s` },
      height: 520, xaxis: { title: { text: `${x} at the start` }, ...AXIS_NUMBERS },
      yaxis: { title: { text: `${y} at the start` }, ...AXIS_NUMBERS } },
  };
}

export function studyFigure(kind, records, settings) {
  if (kind === "basin" && records.some((r) => r.type === "basin_row")) {
    return basinFigure(records, settings);
  }
  if (kind === "attractors" && records.some((r) => r.type === "speed_attractors")) {
    return attractorsFigure(records);
  }
  const drawn = ["map_point", "hopf_curve", ...CONTINUED.map(([type]) => type)];
  if (kind === "map" && records.some((r) => drawn.includes(r.type))) {
    return mapFigure(records);
  }
  if (kind === "lyapunov" && records.length && records[0].lyapunov) {
    const { lyapunov, lyapunov_check: check, classification } = records[0];
    return lyapunovFigure(lyapunov, check, classification ? classification.label : null);
  }
  if (kind === "calibration" && records.some((r) => r.type === "evaluation")) {
    return calibrationFigure(records);
  }
  return null;
}
