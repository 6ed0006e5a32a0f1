// The sweep's view: run or open a sweep, watch its resultant, hysteresis and Σ diagrams grow,
// the list of recent sweeps.

import { ApiError, followJob, getJson, submitJob } from "./api.js";
import { readForm } from "./forms.js";
import {
  classificationRanges, hysteresisFigure, resultantFigure, sectionsFigure,
} from "./views.js";
import { nameFigure } from "./exports.js";
import { tableRow } from "./dom.js";
import { compareBox, compareFigure } from "./compare.js";
import {
  $, comparison, draw, followInForms, params, saveView, shownDirection, state,
} from "./page.js";
import { drawOverlay } from "./continuation-view.js";
import { analyse } from "./analysis-view.js";

export function drawSweep() {
  const records = state.records;
  const compared = state.sweep ? comparison.withShown(state.sweep, records) : null;
  if (compared) {
    draw("resultant", compareFigure(compared.sweeps, "resultant", shownDirection(), "yt",
      compared.keys));
    draw("hysteresis", compareFigure(compared.sweeps, "hysteresis", "up", "yt", compared.keys));
  } else {
    draw("resultant", resultantFigure(records, shownDirection()));
    draw("hysteresis", hysteresisFigure(records));
  }
  $("#compare-status").textContent = compared ? `Compared with ${compared.sweeps.length - 1} ` +
    `sweep${compared.sweeps.length > 2 ? "s" : ""} (${compared.keys.length
      ? `what differs: ${compared.keys.join(", ")}` : "the same request"}).` : "";
  draw("sections", sectionsFigure(records));
  const body = $("#ranges tbody");
  body.replaceChildren(...classificationRanges(records).map((range) => tableRow(
    [range.direction, range.from.toFixed(2), range.to.toFixed(2), range.label])));
  const total = state.sweep ? state.sweep.progress.total : 0;
  $("#sweep-progress").value = total ? records.length / total : 0;
  drawOverlay();
}

export function setStatus(text) {
  $("#sweep-status").textContent = text;
}

// Analyse the pending point of a reopened view once its record is there.
export function analysePending() {
  const point = state.pending;
  if (point && state.records.some((r) => r.direction === point.direction
    && r.speed === point.speed)) {
    state.pending = null;
    analyse(point.direction, point.speed);
  }
}

export function showSweep(job, shown = null) {
  if (state.stop) state.stop();
  state.sweep = job;
  state.records = [];
  state.point = null;  // (the analysis shown was of the sweep before)
  const spec = job.spec;
  followInForms(job, $("#sweep-form"));
  for (const element of ["resultant", "hysteresis", "sections"]) {
    nameFigure(element, `${element}-${job.id.slice(0, 8)}`);
  }
  // Show a direction that the sweep has.
  const direction = shown || (spec.direction === "down" ? "down" : "up");
  document.querySelector(`input[name=shown-direction][value=${direction}]`).checked = true;
  setStatus(`Sweep ${job.id.slice(0, 8)}: ${spec.v_start}–${spec.v_end} m/s, step ${spec.dv}, ` +
    `${spec.direction}: ${job.status}`);
  $("#cancel-sweep").hidden = !["queued", "running"].includes(job.status);
  drawSweep();
  if (comparison.ids().length) comparison.ensurePreset(spec.params).then(drawSweep);
  state.stop = followJob(job.id, (records) => {
    for (const record of records) state.records.push(record);  // (a backlog can be long)
    setStatus(`Sweep ${job.id.slice(0, 8)}: ${state.records.length} of ` +
      `${job.progress.total} speeds`);
    drawSweep();
    analysePending();
  }, (end) => {
    state.sweep = { ...state.sweep, status: end.status };
    setStatus(`Sweep ${job.id.slice(0, 8)}: ${end.status}, ${end.records} speeds` +
      (end.error ? `: ${end.error}` : ""));
    $("#cancel-sweep").hidden = true;
    drawSweep();
    analysePending();
    state.pending = null;
    listJobs();
  });
  listJobs();
  saveView();
}

export async function runSweep(event) {
  event.preventDefault();
  $("#form-errors").textContent = "";
  try {
    const spec = { ...readForm($("#sweep-options"), "sweep"), params: params() };
    showSweep(await submitJob(spec));
  } catch (error) {
    $("#form-errors").textContent = error instanceof ApiError ? error.lines().join("\n")
      : String(error);
  }
}

export async function listJobs() {
  let jobs;
  try {
    ({ jobs } = await getJson("/jobs?kind=sweep&limit=15"));
  } catch (error) {  // e.g. a service whose reads need the token: say so, do not stall
    const item = document.createElement("li");
    item.textContent = error instanceof ApiError ? `${error.message}: enter the token above`
      : String(error);
    $("#jobs").replaceChildren(item);
    return;
  }
  $("#jobs").replaceChildren(...jobs.map((job) => {
    const item = document.createElement("li");
    const spec = job.spec;
    const overrides = Object.entries(spec.params.overrides || {}).map(([k, v]) => `${k}=${v}`);
    item.textContent = `${spec.v_start}–${spec.v_end} m/s (${spec.direction}, ` +
      `step ${spec.dv}), ${[spec.params.preset, ...overrides].join(", ")}: ${job.status}`;
    item.dataset.id = job.id;
    item.classList.toggle("current", state.sweep !== null && state.sweep.id === job.id);
    item.addEventListener("click", () => showSweep(job));
    item.prepend(compareBox(comparison, job, async (error) => {
      if (state.sweep) await comparison.ensurePreset(state.sweep.spec.params);
      drawSweep();
      if (error) $("#compare-status").textContent = String(error);
      saveView();
    }));
    return item;
  }));
}

export function markCompared() {
  for (const box of document.querySelectorAll("#jobs li[data-id] input.compare")) {
    box.checked = comparison.ids().includes(box.parentElement.dataset.id);
  }
}
