// The continuation's view: the tree of branches with its special points, the root locus, the
// cycles, the table of special points, a sweep under the branches (view 12), the recent ones.

import { ApiError, followJob, getJson, submitJob } from "./api.js";
import { readForm } from "./forms.js";
import { branchFigure, cyclesFigure, overlayFigure, rootLocusFigure } from "./views.js";
import { nameFigure } from "./exports.js";
import { tableRow } from "./dom.js";
import { compareBox, compareBranchFigure } from "./compare.js";
import {
  $, branchComparison, draw, followInForms, params, saveView, shownDirection, state,
} from "./page.js";
import { onClick } from "./analysis-view.js";

// View 12: the shown sweep under the shown continuation's branches, saying whether the two
// were computed with the same parameters (else they need not agree). A click on a sweep's
// point analyses it, as on the sweep's own diagrams (once drawn, the plot takes the handler).
let overlayClicks = false;

export function drawOverlay() {
  if (!state.continuation) return;
  const { job, records } = state.continuation;
  const sweep = state.sweep;
  const direction = sweep ? shownDirection() : "up";
  draw("overlay", overlayFigure(sweep ? state.records : [], records,
    $("#overlay-measure").value, direction));
  if (!overlayClicks) {
    onClick("overlay");
    overlayClicks = true;
  }
  const same = sweep && JSON.stringify(sweep.spec.params) === JSON.stringify(job.spec.params);
  $("#overlay-status").textContent = sweep ? `the ${direction} sweep ${sweep.id.slice(0, 8)}` +
    ` under continuation ${job.id.slice(0, 8)}` + (same ? ", the same parameters"
    : ": other parameters, they need not agree") : "no sweep shown: run or open one";
}

function drawContinuation() {
  const { job, records } = state.continuation;
  const compared = branchComparison.withShown(job, records);
  draw("branch", compared ? compareBranchFigure(compared.sweeps, compared.keys)
    : branchFigure(records));
  draw("locus", rootLocusFigure(records));
  draw("cycles", cyclesFigure(records));
  drawOverlay();
  $("#continuation-progress").value = job.progress.total ? records.length / job.progress.total : 0;
}

export async function runContinuation(event) {
  event.preventDefault();
  $("#continuation-errors").textContent = "";
  let job;
  try {
    job = await submitJob({ ...readForm($("#continuation-options"), "continuation"),
      params: params() });
  } catch (error) {
    $("#continuation-errors").textContent = error instanceof ApiError
      ? error.lines().join("\n") : String(error);
    return;
  }
  showContinuation(job);
}

export function showContinuation(job) {
  if (state.continuation) state.continuation.stop();
  state.continuation = { job, records: [], stop: null };
  $("#special-points tbody").replaceChildren();
  $("#special-points-status").textContent = "listed when the continuation has ended";
  followInForms(job, $("#continuation-form"));
  for (const element of ["branch", "locus", "cycles", "overlay"]) {
    nameFigure(element, `${element}-${job.id.slice(0, 8)}`);
  }
  saveView();
  listContinuations();
  if (branchComparison.ids().length) {
    branchComparison.ensurePreset(job.spec.params).then(drawContinuation);
  }
  $("#continuation-view").hidden = false;
  $("#continuation-status").textContent = `Continuation ${job.id.slice(0, 8)}: ${job.status}`;
  state.continuation.stop = followJob(job.id, (records) => {
    for (const record of records) state.continuation.records.push(record);
    const orbits = state.continuation.records.filter((r) => r.type === "orbit");
    const branches = state.continuation.records.filter((r) => r.type === "branch").length;
    const last = orbits[orbits.length - 1];
    $("#continuation-status").textContent = `Continuation ${job.id.slice(0, 8)}: ` +
      `${orbits.length} points on ${branches} branch${branches === 1 ? "" : "es"}` +
      (last ? `, branch ${last.branch} at V = ${last.value.toFixed(3)} m/s` : "");
    drawContinuation();
  }, (end) => {
    $("#continuation-status").textContent = `Continuation ${job.id.slice(0, 8)}: ${end.status}` +
      (end.error ? `: ${end.error}` : "");
    $("#continuation-progress").value = 1;
    listContinuations();
    showSpecialPoints(job);
  });
}

// The table of special points of a continuation that has ended: the document's own
// (bogie.studies.branches.special_points_table), as the API serves it.
async function showSpecialPoints(job) {
  let result;
  try {
    result = await getJson(`/jobs/${job.id}/result`);
  } catch (error) {
    $("#special-points-status").textContent = error instanceof ApiError ? error.message
      : String(error);
    return;
  }
  if (!state.continuation || state.continuation.job.id !== job.id) return;
  const rows = result.special_points || [];
  $("#special-points-status").textContent = `${rows.length} special point` +
    `${rows.length === 1 ? "" : "s"} of continuation ${job.id.slice(0, 8)}`;
  const cells = (row) => [row.label, row.kind, String(row.branch), row.speed.toFixed(6),
    row.precision.toExponential(1), row.period.toFixed(5), (row.max_abs_yw1 * 1e3).toFixed(4),
    Math.hypot(...row.leading_multiplier).toFixed(4),
    `${row.stable_before ? "stable" : "unstable"} → ${row.stable_after ? "stable" : "unstable"}`,
    row.strike || ""];
  $("#special-points tbody").replaceChildren(...rows.map((row) => tableRow(cells(row), "td",
    { title: row.located_by })));
}

// The recent continuations: a click opens one, a box overlays it on the shown one.
export async function listContinuations() {
  let jobs;
  try {
    ({ jobs } = await getJson("/jobs?kind=continuation&limit=15"));
  } catch {
    return;  // (the sweeps' list says why)
  }
  const shown = state.continuation ? state.continuation.job : null;
  $("#continuation-jobs").replaceChildren(...jobs.map((job) => {
    const item = document.createElement("li");
    const spec = job.spec;
    const overrides = Object.entries(spec.params.overrides || {}).map(([k, v]) => `${k}=${v}`);
    item.textContent = `${spec.v_min}–${spec.v_max} m/s, ${spec.max_points} points, ` +
      `${[spec.params.preset, ...overrides].join(", ")}: ${job.status}`;
    item.dataset.id = job.id;
    item.classList.toggle("current", shown !== null && shown.id === job.id);
    item.addEventListener("click", () => showContinuation(job));
    item.prepend(compareBox(branchComparison, job, async (error) => {
      if (error) $("#continuation-status").textContent = String(error);
      if (state.continuation) {
        await branchComparison.ensurePreset(state.continuation.job.spec.params);
        drawContinuation();
      }
      saveView();
    }));
    return item;
  }));
}
