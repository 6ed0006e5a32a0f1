// What the dashboard's views share: the state of the page (the jobs shown, their records),
// the element lookup, drawing a figure, the view in the address, the forms' parameters.

import { fillValues } from "./forms.js";
import { withoutFakeAxes } from "./views.js";
import { asSvg, plotConfig as exportConfig } from "./exports.js";
import { writeView } from "./viewstate.js";
import { Comparison } from "./compare.js";

export const $ = (selector) => document.querySelector(selector);
const plotConfig = exportConfig();  // PNG and SVG downloads at publication size
export const comparison = new Comparison();  // the sweeps overlaid on the shown one
export const branchComparison = new Comparison();  // the continuations overlaid on the shown one

export const state = {
  sweep: null,        // the job shown
  records: [],        // its records so far
  stop: null,         // stops following it
  analysis: null,     // the last analysis document
  continuation: null, // {job, records, stop}
  studies: {},        // the service's studies by name (GET /studies)
  study: null,        // {job, records, stop} of the "any study" form
  point: null,        // the analysed point: {direction, speed}
  pending: null,      // a point of a reopened view, analysed once its record has come
  analysisJob: null,  // the job of the analysis shown
  stateNames: [],     // the model's, from GET /studies
};
window.bogieLab = state;  // for the browser tests and for the curious

// A browser without WebGL (no GPU, no software renderer) draws no scattergl point: SVG then.
const WEBGL = (() => {
  try {
    return Boolean(document.createElement("canvas").getContext("webgl"));
  } catch {
    return false;
  }
})();

export function draw(element, shown) {
  const figure = withoutFakeAxes(shown);
  Plotly.react(element, WEBGL ? figure.data : asSvg(figure.data), figure.layout, plotConfig);
}

export function shownDirection() {
  return document.querySelector("input[name=shown-direction]:checked").value;
}

// The view in the address (viewstate.js): a copied link opens the same view.
export function saveView() {
  writeView({
    sweep: state.sweep ? state.sweep.id : null, shown: state.sweep ? shownDirection() : null,
    point: state.point || state.pending, component: $("#series-component").value || null,
    compare: comparison.ids(), continuation: state.continuation ? state.continuation.job.id : null,
    compareContinuations: branchComparison.ids(),
  });
}

// The forms follow the job shown: its parameters (preset and overrides, which the editor
// reads) and its options, so that "Run sweep" or "Continue" goes on with the bogie and the
// range on screen.
export function followInForms(job, form) {
  const { preset, overrides } = job.spec.params;
  const select = $("#preset");
  if (![...select.options].some((o) => o.value === preset)) select.add(new Option(preset, preset));
  select.value = preset;
  $("#sweep-form textarea[name=overrides]").value = Object.entries(overrides || {})
    .map(([name, value]) => `${name}=${value}`).join("\n");
  select.dispatchEvent(new Event("change"));
  fillValues(form, state.studies[job.kind], job.spec);
}

function parseOverrides(text) {
  const overrides = {};
  for (const line of text.split("\n").map((l) => l.trim()).filter(Boolean)) {
    const [name, value] = line.split("=").map((part) => part.trim());
    overrides[name] = value === undefined || value === "" ? NaN : Number(value);
  }
  return overrides;
}

// The parameters of the sweep form (preset and overrides), shared by the continuation.
export function params() {
  const form = new FormData($("#sweep-form"));
  return { preset: form.get("preset"), overrides: parseOverrides(form.get("overrides")) };
}
