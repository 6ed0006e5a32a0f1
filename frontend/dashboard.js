// The dashboard: run or open a sweep, watch its resultant diagram grow, click a speed to
// analyse the motion there. State lives here; figures come from views.js, I/O from api.js.

import { ApiError, cancelJob, followJob, getJson, setToken, submitJob } from "./api.js";
import { startEditor } from "./editor.js";
import { buildForm, fillValues, layoutForm, readForm } from "./forms.js";
import {
  OVERLAY_MEASURES, analysisFigures, branchFigure, classificationRanges, cyclesFigure,
  hysteresisFigure, overlayFigure, resultantFigure, rootLocusFigure, sectionsFigure,
  sensitivityFigure, studyFigure, withoutFakeAxes,
} from "./views.js";
import { asSvg, nameFigure, plotConfig as exportConfig, resultButtons } from "./exports.js";
import { appliedOverrides, showCalibration } from "./calibration.js";
import { tableRow } from "./dom.js";
import { readView, writeView } from "./viewstate.js";
import { Comparison, compareBox, compareBranchFigure, compareFigure } from "./compare.js";

let STATE_NAMES = [];  // the model's, from GET /studies
const $ = (selector) => document.querySelector(selector);
const plotConfig = exportConfig();  // PNG and SVG downloads at publication size
const comparison = new Comparison();  // the sweeps overlaid on the shown one
const branchComparison = new Comparison();  // the continuations overlaid on the shown one

const state = {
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

function draw(element, shown) {
  const figure = withoutFakeAxes(shown);
  Plotly.react(element, WEBGL ? figure.data : asSvg(figure.data), figure.layout, plotConfig);
}

function shownDirection() {
  return document.querySelector("input[name=shown-direction]:checked").value;
}

function drawSweep() {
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

// View 12: the shown sweep under the shown continuation's branches, saying whether the two
// were computed with the same parameters (else they need not agree). A click on a sweep's
// point analyses it, as on the sweep's own diagrams (once drawn, the plot takes the handler).
let overlayClicks = false;

function drawOverlay() {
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

function setStatus(text) {
  $("#sweep-status").textContent = text;
}

// The view in the address (viewstate.js): a copied link opens the same view.
function saveView() {
  writeView({
    sweep: state.sweep ? state.sweep.id : null, shown: state.sweep ? shownDirection() : null,
    point: state.point || state.pending, component: $("#series-component").value || null,
    compare: comparison.ids(), continuation: state.continuation ? state.continuation.job.id : null,
    compareContinuations: branchComparison.ids(),
  });
}

// Open the view of a link: the sweep from the store, its shown direction, the compared sweeps,
// the continuation; the analysed point is clicked again once its record has come.
async function openView(view) {
  if (view.component && STATE_NAMES.includes(view.component)) {
    $("#series-component").value = view.component;
  }
  try {
    await Promise.all([...view.compare.map((id) => comparison.set(id, true)),
      ...view.compareContinuations.map((id) => branchComparison.set(id, true))]);
    if (view.sweep && !(state.sweep && state.sweep.id === view.sweep)) {
      state.point = null;
      state.pending = view.point;
      showSweep(await getJson(`/jobs/${view.sweep}`), view.shown);
    } else {
      if (view.shown) {
        document.querySelector(`input[name=shown-direction][value=${view.shown}]`).checked = true;
        drawSweep();
      }
      const point = view.point;
      if (point && !(state.point && state.point.direction === point.direction
        && state.point.speed === point.speed)) {
        state.pending = point;  // (now, or when its record comes)
        analysePending();
      }
      if (view.component) drawAnalysis();
    }
    if (view.continuation && !(state.continuation
      && state.continuation.job.id === view.continuation)) {
      showContinuation(await getJson(`/jobs/${view.continuation}`));
    }
  } catch (error) {
    setStatus(`This link's view cannot be opened: ${error instanceof ApiError ? error.message
      : String(error)}`);
  }
  markCompared();
  listContinuations();
}

// Analyse the pending point of a reopened view once its record is there.
function analysePending() {
  const point = state.pending;
  if (point && state.records.some((r) => r.direction === point.direction
    && r.speed === point.speed)) {
    state.pending = null;
    analyse(point.direction, point.speed);
  }
}

// The forms follow the job shown: its parameters (preset and overrides, which the editor
// reads) and its options, so that "Run sweep" or "Continue" goes on with the bogie and the
// range on screen.
function followInForms(job, form) {
  const { preset, overrides } = job.spec.params;
  const select = $("#preset");
  if (![...select.options].some((o) => o.value === preset)) select.add(new Option(preset, preset));
  select.value = preset;
  $("#sweep-form textarea[name=overrides]").value = Object.entries(overrides || {})
    .map(([name, value]) => `${name}=${value}`).join("\n");
  select.dispatchEvent(new Event("change"));
  fillValues(form, state.studies[job.kind], job.spec);
}

function showSweep(job, shown = null) {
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

function parseOverrides(text) {
  const overrides = {};
  for (const line of text.split("\n").map((l) => l.trim()).filter(Boolean)) {
    const [name, value] = line.split("=").map((part) => part.trim());
    overrides[name] = value === undefined || value === "" ? NaN : Number(value);
  }
  return overrides;
}

// The parameters of the sweep form (preset and overrides), shared by the continuation.
function params() {
  const form = new FormData($("#sweep-form"));
  return { preset: form.get("preset"), overrides: parseOverrides(form.get("overrides")) };
}

async function runSweep(event) {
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

async function runContinuation(event) {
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

function showContinuation(job) {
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
async function listContinuations() {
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

function chooseStudy() {
  const study = state.studies[$("#study-name").value];
  $("#study-description").textContent = study.description;
  buildForm($("#study-options"), study);
}

async function runStudy(event) {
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
  const drawStudy = () => {
    const figure = studyFigure(name, state.study.records);
    if (!figure) return;
    $("#study-plot").hidden = false;
    draw("study-plot", figure);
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

async function listJobs() {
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

function markCompared() {
  for (const box of document.querySelectorAll("#jobs li[data-id] input.compare")) {
    box.checked = comparison.ids().includes(box.parentElement.dataset.id);
  }
}

// Analyse the motion at the speed of a clicked point, from the state the sweep left there
// (so the analysis sees the attractor the sweep followed).
let analysisRequests = 0;

// The state a sweep's record left (its final state), by component name.
const stateLeft = (record) => Object.fromEntries(STATE_NAMES.map((name, k) => [name,
  record.final_state[k]]));

async function analyse(direction, speed) {
  const record = state.records.find((r) => r.direction === direction && r.speed === speed);
  if (!record) return;
  const spec = {
    ...readForm($("#analysis-options"), "analysis"), params: state.sweep.spec.params,
    speed: record.speed, disturbance: stateLeft(record), components: STATE_NAMES,
  };
  $("#analysis-title").textContent = `Analysis at V = ${record.speed} m/s (${direction} sweep)`;
  $("#analysis-status").textContent = "computing…";
  $("#analysis-errors").textContent = "";
  $("#run-analysis").disabled = false;
  $("#lyapunov-study").disabled = false;
  state.point = { direction, speed };
  saveView();
  const request = ++analysisRequests;  // a later click wins over an earlier one
  try {
    const job = await submitJob(spec);
    let result = null;
    followJob(job.id, (records) => { result = records[0]; }, (end) => {
      if (request !== analysisRequests) return;
      if (!result || end.status !== "succeeded") {
        $("#analysis-status").textContent = `analysis ${end.status}: ${end.error || ""}`;
        return;
      }
      state.analysis = result;
      state.analysisJob = job;
      for (const element of ["phase", "poincare", "spectrum", "lyapunov", "series"]) {
        nameFigure(element, `${element}-${direction}-${speed}`);
      }
      $("#analysis-status").textContent = `${result.classification.label}`;
      drawAnalysis();
    });
  } catch (error) {
    $("#analysis-status").textContent = "not computed";
    $("#analysis-errors").textContent = error instanceof ApiError ? error.lines().join("\n")
      : String(error);
  }
}

// The Lyapunov study (longer averages, more exponents) from the state the sweep left at the
// clicked speed: the Any study form filled, for the user to adjust and run.
function lyapunovFromPoint() {
  const { direction, speed } = state.point;
  const record = state.records.find((r) => r.direction === direction && r.speed === speed);
  if (!record) return;
  $("#study-name").value = "lyapunov";
  chooseStudy();
  fillValues($("#study-options"), state.studies.lyapunov, {
    speed: record.speed,
    disturbance: stateLeft(record),
  });
  $("#study-form").scrollIntoView();
  $("#run-study").focus();
}

function drawAnalysis() {
  saveView();
  if (!state.analysis) return;
  const figures = analysisFigures(state.analysis, $("#series-component").value);
  for (const [name, figure] of Object.entries(figures)) draw(name, figure);
}

function onClick(element) {
  document.getElementById(element).on("plotly_click", (event) => {
    const point = event.points[0];
    if (point && point.customdata) analyse(point.customdata[0], point.customdata[1]);
  });
}

// The preset list: the shipped ones, and the users' where the token lets this page read them
// (a token given later adds those; none is taken away: the editor may have just saved one).
function addPresets(presets) {
  const listed = new Set([...$("#preset").options].map((option) => option.value));
  for (const name of presets.presets) {
    if (!listed.has(name)) $("#preset").add(new Option(name, name));
  }
}

async function start() {
  const token = $("#token");
  token.value = sessionStorage.getItem("bogie-token") || "";
  setToken(token.value);
  const [health, presets, studies] = await Promise.all([getJson("/health"),
    getJson("/presets"), getJson("/studies")]);
  STATE_NAMES = studies.state_names;
  for (const study of studies.studies) state.studies[study.name] = study;
  layoutForm($("#sweep-options"), state.studies.sweep);
  layoutForm($("#continuation-options"), state.studies.continuation);
  layoutForm($("#analysis-options"), state.studies.analysis);
  $("#study-name").replaceChildren(...studies.studies.map((s) => new Option(
    `${s.name}: ${s.title}`, s.name)));
  $("#study-name").addEventListener("change", chooseStudy);
  chooseStudy();
  $("#version").textContent = `v${health.version}`;
  addPresets(presets);
  $("#preset").value = presets.default;
  $("#overlay-measure").replaceChildren(...Object.entries(OVERLAY_MEASURES).map(
    ([value, text]) => new Option(text, value)));
  $("#overlay-measure").addEventListener("change", drawOverlay);
  $("#series-component").replaceChildren(...STATE_NAMES.map((n) => new Option(n, n)));
  $("#series-component").value = "yt";
  $("#series-component").addEventListener("change", drawAnalysis);
  token.addEventListener("change", () => {
    setToken(token.value);
    sessionStorage.setItem("bogie-token", token.value);
    listJobs();
    getJson("/presets").then(addPresets);
  });
  $("#sweep-form").addEventListener("submit", runSweep);
  $("#analysis-form").addEventListener("submit", (event) => {
    event.preventDefault();
    if (state.point) analyse(state.point.direction, state.point.speed);
  });
  $("#lyapunov-study").addEventListener("click", () => state.point && lyapunovFromPoint());
  $("#continuation-form").addEventListener("submit", runContinuation);
  $("#study-form").addEventListener("submit", runStudy);
  $("#cancel-sweep").addEventListener("click", () => state.sweep && cancelJob(state.sweep.id));
  for (const input of document.querySelectorAll("input[name=shown-direction]")) {
    input.addEventListener("change", () => { drawSweep(); saveView(); });
  }
  resultButtons($("#sweep-view"), () => state.sweep);
  resultButtons($("#analysis-view"), () => state.analysisJob);
  resultButtons($("#continuation-view"), () => state.continuation && state.continuation.job);
  resultButtons($("#study-view"), () => state.study && state.study.job);
  drawSweep();
  for (const element of ["resultant", "hysteresis", "sections"]) onClick(element);
  await startEditor(presets.default);  // the parameter editor (editor.js) feeds the overrides
  await listJobs();
  await openView(readView());
  window.addEventListener("hashchange", () => openView(readView()));
  document.body.dataset.ready = "true";
}

start();
