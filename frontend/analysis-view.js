// The analysis of a clicked point: its views 7 to 11, from the state the sweep left there.

import { ApiError, followJob, submitJob } from "./api.js";
import { fillValues, readForm } from "./forms.js";
import { analysisFigures } from "./views.js";
import { nameFigure } from "./exports.js";
import { $, draw, saveView, state } from "./page.js";
import { chooseStudy } from "./study-view.js";

// Analyse the motion at the speed of a clicked point, from the state the sweep left there
// (so the analysis sees the attractor the sweep followed).
let analysisRequests = 0;

// The state a sweep's record left (its final state), by component name.
const stateLeft = (record) => Object.fromEntries(state.stateNames.map((name, k) => [name,
  record.final_state[k]]));

export async function analyse(direction, speed) {
  const record = state.records.find((r) => r.direction === direction && r.speed === speed);
  if (!record) return;
  const spec = {
    ...readForm($("#analysis-options"), "analysis"), params: state.sweep.spec.params,
    speed: record.speed, disturbance: stateLeft(record), components: state.stateNames,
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
export function lyapunovFromPoint() {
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

export function drawAnalysis() {
  saveView();
  if (!state.analysis) return;
  const figures = analysisFigures(state.analysis, $("#series-component").value);
  for (const [name, figure] of Object.entries(figures)) draw(name, figure);
}

export function onClick(element) {
  document.getElementById(element).on("plotly_click", (event) => {
    const point = event.points[0];
    if (point && point.customdata) analyse(point.customdata[0], point.customdata[1]);
  });
}
