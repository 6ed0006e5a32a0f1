// Compare sweeps: the resultant and hysteresis diagrams of two or more sweeps overlaid, each
// named in the legend by what differs between their requests (parameters as the bogie has
// them: an override, or the preset's value where a sweep has none; options as submitted).
// The same for continuations: their trees of branches overlaid on view 1 of docs/figures.md.

import { followJob, getJson } from "./api.js";
import { byDirection, peakAmplitude, sectionAxisRange, stabilityRuns } from "./views.js";
import { AXIS_NUMBERS } from "./figure_style.js";

const PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf",
  "#bcbd22"];
const MM = 1e3;
const NAMED_PRESET_DIFFERENCES = 3;  // at most this many of the presets' own differences named

const shown = (value) => (value === null || value === undefined ? "none"
  : Array.isArray(value) ? value.join(",") : String(value));

// A request's settings as "name" -> shown value: the preset, every parameter that any of the
// compared requests overrides (`names`; its value from the preset where this one does not),
// and the options (nested ones as "disturbance.yw1").
export function flatSpec(spec, presetValues, names) {
  const { kind: _kind, params, ...options } = spec;
  const flat = { preset: params.preset };
  for (const name of names) {
    const override = (params.overrides || {})[name];
    flat[name] = shown(override !== undefined ? override : (presetValues || {})[name]);
  }
  const walk = (prefix, value) => {
    if (value && typeof value === "object" && !Array.isArray(value)) {
      for (const [key, inner] of Object.entries(value)) walk(`${prefix}.${key}`, inner);
    } else {
      flat[prefix] = shown(value);
    }
  };
  for (const [key, value] of Object.entries(options)) walk(key, value);
  return flat;
}

// What differs between the requests `specs` (job specs), given the presets' values by name
// (a Map):
// {keys: the differing settings, labels: per spec "name=value, ..." of those keys}.
export function specDifferences(specs, presets) {
  // (A job's own values where it has them: a user preset's, put in at submission.)
  const values = specs.map((s) => s.params.values || presets.get(s.params.preset) || {});
  // The parameters any request overrides, and those in which the presets differ where they
  // are few (a user preset of mu = 0.3 against the one it was saved from; two unrelated
  // presets differ in most values, and their names say so).
  const overridden = specs.flatMap((s) => Object.keys(s.params.overrides || {}));
  const presetNames = [...new Set(values.flatMap(Object.keys))].filter((name) =>
    new Set(values.map((v) => shown(v[name]))).size > 1);
  const names = [...new Set([...overridden,
    ...(presetNames.length <= NAMED_PRESET_DIFFERENCES ? presetNames : [])])].sort();
  const flats = specs.map((s, k) => flatSpec(s, values[k], names));
  const keys = [...new Set(flats.flatMap(Object.keys))].filter((key) =>
    new Set(flats.map((f) => f[key] ?? "none")).size > 1);
  const labels = flats.map((f) => keys.map((key) => `${key}=${f[key] ?? "none"}`).join(", "));
  return { keys, labels };
}

// The legend's names of compared sweeps ({job, records}): what differs, or the job's id where
// nothing does.
export function sweepLabels(sweeps, presets) {
  const { keys, labels } = specDifferences(sweeps.map((s) => s.job.spec), presets);
  return { keys, labels: labels.map((label, k) => label || `job ${sweeps[k].job.id.slice(0, 8)}`) };
}

const SYMBOLS = { "up-1": "circle", "up-2": "x", "down-1": "circle-open",
  "down-2": "diamond-open" };

// Views 5 and 6 of several sweeps ({job, records, label}; the first is the sweep shown, its
// points clickable): mode "resultant" (one direction) or "hysteresis" (up and down). A colour
// per sweep; Sigma1 and R(Sigma2), up and down, told apart by the marker.
export function compareFigure(sweeps, mode, direction = "up", component = "yt", keys = []) {
  const data = [];
  const directions = mode === "resultant" ? [direction] : ["up", "down"];
  sweeps.forEach((sweep, k) => {
    const colour = PALETTE[k % PALETTE.length];
    for (const d of directions) {
      const records = byDirection(sweep.records, d);
      for (const section of [1, 2]) {
        const x = [], y = [], customdata = [];
        for (const record of records) {
          const values = record[section === 1 ? "sigma1" : "sigma2"][component] || [];
          for (const value of values) {
            x.push(record.speed);
            y.push((section === 1 ? MM : -MM) * value);
            customdata.push([d, record.speed]);
          }
        }
        const name = `${sweep.label}: ${d} ${section === 1 ? "Σ1" : "R(Σ2)"}`;
        data.push({ type: "scattergl", mode: "markers", name, x, y, legendgroup: sweep.label,
          customdata: k === 0 ? customdata : undefined,
          marker: { size: 5, color: colour, symbol: SYMBOLS[`${d}-${section}`] },
          hovertemplate: `${name}<br>V = %{x:.3f} m/s<br>%{y:.4f} mm<extra></extra>` });
      }
    }
  });
  const peak = sweeps.reduce((m, s) => Math.max(m, peakAmplitude(s.records, component)), 0);
  const range = sectionAxisRange(data.flatMap((t) => t.y), peak);
  const what = keys.length ? `what differs: ${keys.join(", ")}` : "the same request";
  const title = mode === "resultant"
    ? `Resultant bifurcation diagrams, ${direction} sweeps compared`
    : "Hysteresis: up and down sweeps compared";
  return {
    data,
    layout: { template: { layout: { xaxis: AXIS_NUMBERS, yaxis: AXIS_NUMBERS } },
      hovermode: "closest", margin: { t: 40, r: 20 }, height: 420,
      title: { text: title },
      legend: { title: { text: what } },
      xaxis: { title: { text: "speed V [m/s]" } },
      yaxis: { title: { text: `${component} [mm]` },
        ...(range ? { range, autorange: false } : {}) } },
  };
}

// View 1 of several continuations ({job, records, label}; records of a continuation job): each
// tree's branches in its colour (stable solid, unstable dashed), its Hopf point A and special
// points labelled.
export function compareBranchFigure(trees, keys = []) {
  const data = [];
  trees.forEach((tree, k) => {
    const colour = PALETTE[k % PALETTE.length];
    const orbits = tree.records.filter((r) => r.type === "orbit");
    const branches = tree.records.filter((r) => r.type === "branch");
    let first = true;
    for (const branch of branches) {
      const points = orbits.filter((p) => p.branch === branch.branch);
      for (const run of stabilityRuns(points)) {
        const stable = run[0].stable;
        data.push({ type: "scatter", mode: "lines", name: tree.label, legendgroup: tree.label,
          showlegend: first, x: run.map((p) => p.value), y: run.map((p) => p.max_abs_yw1 * MM),
          line: { color: colour, dash: stable ? "solid" : "dash", width: 2 },
          hovertemplate: `${tree.label}, branch ${branch.branch} (${branch.kind}), ` +
            `${stable ? "stable" : "unstable"}<br>V = %{x:.4f} m/s<br>max|yw1| = %{y:.4f} mm` +
            "<extra></extra>" });
        first = false;
      }
    }
    const hopf = tree.records.find((r) => r.type === "hopf");
    const marks = hopf ? [["A", hopf.value, 0]] : [];
    for (const p of orbits) {
      if (p.special) marks.push([p.special.label, p.value, p.max_abs_yw1 * MM]);
    }
    data.push({ type: "scatter", mode: "markers+text", name: `${tree.label}: special points`,
      legendgroup: tree.label, x: marks.map((m) => m[1]), y: marks.map((m) => m[2]),
      text: marks.map((m) => m[0]), textposition: "top left",
      marker: { size: 8, color: colour, symbol: "diamond" },
      hovertemplate: `${tree.label}: %{text} at %{x:.6f} m/s<extra></extra>` });
  });
  return {
    data,
    layout: { template: { layout: { xaxis: AXIS_NUMBERS, yaxis: AXIS_NUMBERS } },
      hovermode: "closest", margin: { t: 40, r: 20 }, height: 420,
      title: { text: "Continuations compared: max |yw1| vs V" },
      legend: { title: { text: keys.length ? `what differs: ${keys.join(", ")}`
        : "the same request" } },
      xaxis: { title: { text: "speed V [m/s]" } }, yaxis: { title: { text: "max |yw1| [mm]" } } },
  };
}

// Every record of a job, from its event stream (a finished job's come at once).
export function jobRecords(id) {
  return new Promise((resolve, reject) => {
    const records = [];
    followJob(id, (batch) => { for (const r of batch) records.push(r); }, (end) => {
      if (end.status === "error") reject(new Error(end.error));
      else resolve(records);
    });
  });
}

// The compared jobs of the page (sweeps, or continuations): loaded from the store (the job and
// its records), with the presets' values their labels need.
export class Comparison {
  constructor() {
    this.wanted = new Set(); // the ids compared, at once (their data may still be loading)
    this.sweeps = new Map(); // id -> {job, records}
    this.presets = new Map(); // preset name -> values (a Map: a name may be "constructor")
  }

  ids() {
    return [...this.wanted];
  }

  // The values of the preset a job's `params` name, unless they carry their own. A preset
  // that cannot be read (a user's, deleted since) labels its parameters "none".
  async ensurePreset(params) {
    const name = params.preset;
    if (params.values || this.presets.has(name)) return;
    try {
      this.presets.set(name, (await getJson(`/presets/${encodeURIComponent(name)}`)).values);
    } catch {
      this.presets.set(name, {});
    }
  }

  // Add the job with this id (its records as stored now), or remove it.
  async set(id, on) {
    if (!on) {
      this.wanted.delete(id);
      this.sweeps.delete(id);
      return;
    }
    this.wanted.add(id);
    try {
      const [job, records] = await Promise.all([getJson(`/jobs/${id}`), jobRecords(id)]);
      await this.ensurePreset(job.spec.params);
      if (this.wanted.has(id)) this.sweeps.set(id, { job, records });
    } catch (error) {
      this.wanted.delete(id);
      throw error;
    }
  }

  // The sweeps to draw, the shown one first (null: nothing is compared), with their labels.
  withShown(job, records) {
    const others = [...this.sweeps.values()].filter((s) => s.job.id !== job.id);
    const { params } = job.spec;
    if (!others.length || !(params.values || this.presets.has(params.preset))) return null;
    const sweeps = [{ job, records }, ...others];
    const { keys, labels } = sweepLabels(sweeps, this.presets);
    return { keys, sweeps: sweeps.map((s, k) => ({ ...s, label: labels[k] })) };
  }
}

// The box of a recent job in a list: ticked, the job is compared (`comparison`); `changed`
// (with the error of a job that cannot be loaded, or null) is called once it is loaded or
// removed. A click on the box does not open the job (its list item's click).
export function compareBox(comparison, job, changed) {
  const box = document.createElement("input");
  box.type = "checkbox";
  box.className = "compare";
  box.title = "compare: overlay on the one shown";
  box.checked = comparison.ids().includes(job.id);
  box.addEventListener("click", (event) => event.stopPropagation());
  box.addEventListener("change", async () => {
    try {
      await comparison.set(job.id, box.checked);
      changed(null);
    } catch (error) {
      box.checked = false;
      changed(error);
    }
  });
  return box;
}
