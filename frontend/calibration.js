// A calibration's result on the page, from the document the API serves (bogie.calibration):
// the fitted values beside their start and bounds (a bound hit marked), the targets beside
// what the fitted bogie computes, the sensitivities as a picture, and "apply the fit to the
// editor" (the fitted values become the form's overrides). Pure but for the DOM it builds.

import { element, tableRow } from "./dom.js";

const shown = (value) => (typeof value === "number" ? String(Number(value.toPrecision(6)))
  : value === null || value === undefined ? "–" : String(value));

function table(id, head, rows) {
  return element("table", { id, className: "calibration-table" },
    element("thead", {}, tableRow(head, "th")),
    element("tbody", {}, ...rows.map((cells) => tableRow(cells))));
}

// The rows of the fitted values: name, start, fitted, bounds, scale, which bound it sits on.
export function unknownRows(result) {
  return result.unknowns.map((u) => [u.name, shown(u.start), shown(u.fitted),
    `[${shown(u.low)}, ${shown(u.high)}]`, u.scale, u.at_bound ? `at its ${u.at_bound} bound` : ""]);
}

// The rows of the targets: quantity (at its speed), asked, computed, relative error or met,
// residual (1: at its tolerance).
export function targetRows(result) {
  return result.targets.map((t) => [t.key, shown(t.value), shown(t.computed),
    t.relative_error === null || t.relative_error === undefined
      ? (t.met === undefined ? "" : t.met ? "met" : "not met") : shown(t.relative_error),
    shown(t.residual)]);
}

// The fitted bogie as override lines (name=value) of its preset: the request's overrides,
// the fitted values over them.
export function appliedOverrides(result) {
  const fitted = Object.fromEntries(result.unknowns.map((u) => [u.name, u.fitted]));
  const values = { ...(result.request.params.overrides || {}), ...fitted };
  return Object.entries(values).map(([name, value]) => `${name}=${value}`).join("\n");
}

// The summary's elements in `container`; `apply` is called with the document on "apply".
export function showCalibration(container, result, apply) {
  const status = element("p", { className: "hint" });
  const free = (result.unidentified || []).length;
  const count = Array.isArray(result.evaluations) ? result.evaluations.length
    : result.evaluations;
  status.textContent = `${result.message}; cost ${shown(result.cost)}; ${count} evaluations; ` +
    `${free} parameter combination${free === 1 ? "" : "s"} not identified by the targets.`;
  const button = element("button", { type: "button", id: "apply-fit",
    textContent: "Apply the fit to the editor" });
  button.addEventListener("click", () => apply(result));
  container.replaceChildren(status, button,
    table("calibration-unknowns", ["unknown", "start", "fitted", "bounds", "scale", ""],
      unknownRows(result)),
    table("calibration-targets", ["target", "asked", "computed", "relative error", "residual"],
      targetRows(result)));
}
