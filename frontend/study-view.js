// The Any study form: every study of the service, its result shown as it comes (a
// calibration's fit in calibration.js).

import { ApiError, followJob, getJson, submitJob } from "./api.js";
import { buildForm, readForm } from "./forms.js";
import { sensitivityFigure, studyFigure } from "./views.js";
import { nameFigure } from "./exports.js";
import { appliedOverrides, showCalibration } from "./calibration.js";
import { $, draw, params, state } from "./page.js";

export function chooseStudy() {
  const study = state.studies[$("#study-name").value];
  $("#study-description").textContent = study.description;
  buildForm($("#study-options"), study);
}

export async function runStudy(event) {
  event.preventDefault();
  const name = $("#study-name").value;
  $("#study-errors").textContent = "";
  let job;
  try {
    job = await submitJob({ ...readForm($("#study-options"), name), params: params() });
  } catch (error) {
    $("#study-errors").textContent = error instanceof ApiError ? error.lines().join("\n")
      : error.message;
    return;
  }
  if (state.study) state.study.stop();
  $("#calibration-summary").replaceChildren();
  $("#calibration-sensitivity").hidden = true;
  state.study = { job, records: [], stop: null, end: null };
  $("#study-csv").hidden = !state.studies[name].csv;
  $("#study-view").hidden = false;
  $("#study-result").textContent = "";
  $("#study-plot").hidden = true;
  nameFigure("study-plot", `${name}-${job.id.slice(0, 8)}`);
  let clicks = false;  // (a plot takes its handler once drawn: the first drawing binds it)
  $("#study-plot").removeAllListeners?.("plotly_click");
  const drawStudy = () => {
    const figure = studyFigure(name, state.study.records, job.spec);
    if (!figure) return;
    $("#study-plot").hidden = false;
    draw("study-plot", figure);
    if (name === "map" && !clicks) clicks = continueOnClick(job);
  };
  const title = `${name} ${job.id.slice(0, 8)}`;
  $("#study-status").textContent = `${title}: ${job.status}`;
  state.study.stop = followJob(job.id, (records) => {
    for (const record of records) state.study.records.push(record);
    const total = job.progress.total;
    $("#study-progress").value = total ? Math.min(state.study.records.length / total, 1) : 0;
    $("#study-status").textContent = `${title}: ${state.study.records.length} records`;
    drawStudy();
  }, async (end) => {
    $("#study-status").textContent = `${title}: ${end.status}` + (end.error ? `: ${end.error}` : "");
    $("#study-progress").value = 1;
    const result = await getJson(`/jobs/${job.id}/result`);
    if (result.format === "bogie.calibration") showFit(result);
    // (a calibration's evaluations, the bulk of it, counted: the JSON button has them all)
    const shownResult = Array.isArray(result.evaluations)
      ? { ...result, evaluations: `${result.evaluations.length} evaluations` } : result;
    const text = JSON.stringify(shownResult, null, 1);
    $("#study-result").textContent = text.length > 20000 ? `${text.slice(0, 20000)}\n…` : text;
    state.study.end = end;
  });
}

// A click on a critical-speed map's point continues the branches from the Hopf point of the
// map's bogie with its parameter at the point's value: the overrides box gets it (the editor
// reads it), the continuation form runs.
function continueOnClick(job) {
  $("#study-plot").on("plotly_click", (event) => {
    const point = event.points && event.points[0];
    if (!point) return;
    const { parameter } = job.spec;
    const kept = Object.entries(job.spec.params.overrides || {})
      .filter(([name]) => name !== parameter).map(([name, value]) => `${name}=${value}`);
    const box = $("#sweep-form textarea[name=overrides]");
    box.value = [...kept, `${parameter}=${point.x}`].join("\n");
    if ($("#preset").value !== job.spec.params.preset) {
      $("#preset").value = job.spec.params.preset;
      $("#preset").dispatchEvent(new Event("change"));  // (the editor loads it, then the box)
    } else {
      box.dispatchEvent(new Event("input"));  // (the editor reads the box)
    }
    $("#continuation-form").requestSubmit();
  });
  return true;
}

// A calibration's fitted values, targets and sensitivities (calibration.js); "apply" puts its
// bogie and fitted values in the form, which the editor reads.
function showFit(result) {
  showCalibration($("#calibration-summary"), result, (fit) => {
    $("#sweep-form textarea[name=overrides]").value = appliedOverrides(fit);
    $("#preset").value = fit.request.params.preset;
    $("#preset").dispatchEvent(new Event("change"));
  });
  if (result.sensitivity && result.sensitivity.matrix.length) {
    $("#calibration-sensitivity").hidden = false;
    draw("calibration-sensitivity", sensitivityFigure(result));
  }
}
