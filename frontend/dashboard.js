// The dashboard: run or open a sweep, watch its resultant diagram grow, click a speed to
// analyse the motion there. This module starts the page; each view lives in its own module
// (page.js: what they share), figures come from views.js, I/O from api.js.

import { ApiError, cancelJob, getJson, setToken } from "./api.js";
import { startEditor } from "./editor.js";
import { layoutForm } from "./forms.js";
import { OVERLAY_MEASURES } from "./views.js";
import { resultButtons } from "./exports.js";
import { readView } from "./viewstate.js";
import { $, branchComparison, comparison, saveView, state } from "./page.js";
import {
  analysePending, drawSweep, listJobs, markCompared, runSweep, setStatus, showSweep,
} from "./sweep-view.js";
import {
  drawOverlay, listContinuations, runContinuation, showContinuation,
} from "./continuation-view.js";
import { chooseStudy, runStudy } from "./study-view.js";
import { analyse, drawAnalysis, lyapunovFromPoint, onClick } from "./analysis-view.js";

// Open the view of a link: the sweep from the store, its shown direction, the compared sweeps,
// the continuation; the analysed point is clicked again once its record has come.
async function openView(view) {
  if (view.component && state.stateNames.includes(view.component)) {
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
  state.stateNames = studies.state_names;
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
  $("#series-component").replaceChildren(...state.stateNames.map((n) => new Option(n, n)));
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
