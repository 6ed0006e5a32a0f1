// The parameter editor: every parameter of the preset chosen in the sweep form, grouped as the
// spec groups them, with its unit, meaning and range (all from the API: GET /presets/NAME
// "parameters", which the core's BogieParams declares), the preset's value beside the edited
// one. The edits are the form's overrides: the editor writes them into its text box (name=value
// lines) and reads what is typed there, so the sweep, the continuation and any study run with
// them. Every change is checked by the API (POST /presets/check): its 422 shows next to the
// field. "Save as" makes a user preset of the edited values (then chosen in the form, with no
// overrides left); a user preset can be deleted; a parameter set goes out and comes in as JSON
// (the body of POST /presets: {name, description, values}; a file of values only, or a
// shipped preset's file, reads too).

import { ApiError, checkParameters, deletePreset, getJson, savePreset } from "./api.js";
import { element } from "./dom.js";

const $ = (selector) => document.querySelector(selector);
const editor = {
  preset: null,   // GET /presets/NAME of the chosen preset
  default: null,  // the service's default preset
  inputs: {},     // by parameter name
  checks: 0,      // the latest check wins over an earlier one
  loads: 0,       // and the latest preset chosen over one chosen before it
};

const presetSelect = () => $("#preset");
const overridesBox = () => $("#sweep-form textarea[name=overrides]");
const isFlag = (name) => typeof editor.preset.values[name] === "boolean";

// The override box's lines, by name (the text after "="), in their order.
function overrideLines() {
  return overridesBox().value.split("\n").map((line) => line.trim()).filter(Boolean)
    .map((line) => {
      const at = line.indexOf("=");
      return at < 0 ? [line, null] : [line.slice(0, at).trim(), line.slice(at + 1).trim()];
    });
}

// The edited value of a parameter as the API reads it: a number where the text is one (else
// the text, which the API refuses naming the field), true or false for the model variant.
function editedValue(name) {
  const text = editor.inputs[name].value.trim();
  if (isFlag(name)) return text === "true";
  const number = Number(text);
  return text !== "" && Number.isFinite(number) ? number : text;
}

export function editedValues() {
  return Object.fromEntries(Object.keys(editor.inputs).map((name) => [name, editedValue(name)]));
}

const shown = (value) => String(value);
const isEdited = (name) => editedValue(name) !== editor.preset.values[name];

// The edits into the override box: one line per edited parameter (the model variant as 0 or
// 1, which the API reads as false or true), the lines of names it does not know kept.
function writeOverrides() {
  const kept = overrideLines().filter(([name]) => !(name in editor.inputs))
    .map(([name, value]) => (value === null ? name : `${name}=${value}`));
  const edited = Object.keys(editor.inputs).filter(isEdited).map((name) => {
    const value = editedValue(name);
    return `${name}=${typeof value === "boolean" ? Number(value) : value}`;
  });
  overridesBox().value = [...kept, ...edited].join("\n");
}

// The override box into the edited column: the preset's values, with the box's on top.
function readOverrides() {
  const overrides = Object.fromEntries(overrideLines());
  for (const [name, input] of Object.entries(editor.inputs)) {
    let value = name in overrides ? overrides[name] : shown(editor.preset.values[name]);
    if (isFlag(name) && name in overrides) value = String(!["0", "false"].includes(value));
    input.value = value ?? "";
  }
  markEdited();
}

function markEdited() {
  let count = 0;
  for (const name of Object.keys(editor.inputs)) {
    const edited = isEdited(name);
    count += edited;
    editor.inputs[name].closest("tr").classList.toggle("edited", edited);
  }
  const kind = editor.preset.user ? "user preset" : "shipped preset";
  $("#editor-summary").textContent = `${editor.preset.name} (${kind})` +
    (count ? `, ${count} edited` : "");
  $("#editor-delete").disabled = !editor.preset.user;
}

function showFieldErrors(errors) {
  for (const cell of document.querySelectorAll("#editor-table [data-error]")) {
    cell.textContent = errors[cell.dataset.error] || "";
  }
}

// A message of the API without pydantic's "Value error, " in front.
const plain = (message) => String(message).replace(/^Value error, /, "");

// 422 errors by field: {"mu": "Input should be greater than 0", ...}.
function valueErrors(error) {
  if (!(error instanceof ApiError) || !Array.isArray(error.detail)) return {};
  const errors = {};
  for (const e of error.detail) {
    const loc = e.loc || [];
    if (loc[1] === "values" && loc.length > 2) errors[loc[2]] = plain(e.msg);
  }
  return errors;
}

// Check the edited values with the API; its errors next to their fields.
async function check() {
  const request = ++editor.checks;
  let errors = {};
  try {
    await checkParameters({ values: editedValues() });
  } catch (error) {
    errors = valueErrors(error);
    if (!Object.keys(errors).length) setStatus(messageOf(error));
  }
  if (request === editor.checks) showFieldErrors(errors);
  return Object.keys(errors).length === 0;
}

const messageOf = (error) => (error instanceof ApiError ? error.lines().join("; ")
  : String(error));

function setStatus(text) {
  $("#editor-status").textContent = text;
}

function buildTable(parameters) {
  const rows = [];
  let group = null;
  for (const parameter of parameters) {
    if (parameter.group !== group) {
      group = parameter.group;
      rows.push(element("tr", { className: "group" },
        element("th", { colSpan: 7, textContent: group })));
    }
    const name = parameter.name;
    let input;
    if (typeof editor.preset.values[name] === "boolean") {
      input = element("select", {}, new Option("true", "true"), new Option("false", "false"));
    } else {
      input = element("input", { type: "text", inputMode: "decimal", size: 16 });
    }
    input.dataset.parameter = name;
    input.setAttribute("aria-label", `${name} [${parameter.unit}]`);
    input.addEventListener("change", () => {
      if (input.value.trim() === "") input.value = shown(editor.preset.values[name]);
      writeOverrides();
      markEdited();
      check();
    });
    editor.inputs[name] = input;
    const row = element("tr", {},
      element("td", {}, element("code", { textContent: name })),
      element("td", { textContent: parameter.meaning }),
      element("td", { textContent: parameter.unit }),
      element("td", { textContent: parameter.allowed }),
      element("td", { className: "preset-value" }),
      element("td", {}, input),
      element("td", { className: "field-error" }));
    row.dataset.name = name;
    row.lastChild.dataset.error = name;
    rows.push(row);
  }
  $("#editor-table tbody").replaceChildren(...rows);
}

async function loadPreset(name) {
  const request = ++editor.loads;
  setStatus("");
  const preset = await getJson(`/presets/${encodeURIComponent(name)}`);
  // (a preset chosen while this one came, by the form following a job or by "Save", wins)
  if (request !== editor.loads) return;
  editor.preset = preset;
  if (!Object.keys(editor.inputs).length) buildTable(editor.preset.parameters);
  for (const row of document.querySelectorAll("#editor-table tr[data-name]")) {
    row.querySelector(".preset-value").textContent = shown(editor.preset.values[row.dataset.name]);
  }
  readOverrides();
  await check();
}

function choosePreset(name) {
  presetSelect().value = name;
  return loadPreset(name);
}

async function saveAs() {
  const name = $("#editor-name").value.trim();
  $("#editor-name-error").textContent = "";
  setStatus("");
  const body = { name, description: `edited from ${editor.preset.name}`,
    values: editedValues() };
  try {
    await savePreset(body);
  } catch (error) {
    const errors = valueErrors(error);
    if (Object.keys(errors).length) showFieldErrors(errors);
    else check();  // (a body refused for its name alone: the values' own errors stay shown)
    const others = error instanceof ApiError && Array.isArray(error.detail)
      ? error.detail.filter((e) => (e.loc || [])[1] !== "values").map((e) => plain(e.msg))
      : [messageOf(error)];  // a taken name (409), a missing token (401)
    $("#editor-name-error").textContent = others.join("; ");
    setStatus(Object.keys(errors).length ? "not saved: see the fields marked" : "not saved");
    return;
  }
  presetSelect().append(new Option(name, name));
  overridesBox().value = overrideLines().filter(([key]) => !(key in editor.inputs))
    .map(([key, value]) => (value === null ? key : `${key}=${value}`)).join("\n");
  $("#editor-name").value = "";
  await choosePreset(name);
  setStatus(`saved as user preset ${name}`);
}

async function removePreset() {
  const name = editor.preset.name;
  try {
    await deletePreset(name);
  } catch (error) {
    setStatus(messageOf(error));
    return;
  }
  for (const option of [...presetSelect().options]) if (option.value === name) option.remove();
  await choosePreset(editor.default);
  setStatus(`deleted user preset ${name}`);
}

function exportValues() {
  const document_ = { name: editor.preset.name, description: editor.preset.description,
    values: editedValues() };
  const link = element("a", {
    href: URL.createObjectURL(new Blob([JSON.stringify(document_, null, 2)],
      { type: "application/json" })),
    download: `${editor.preset.name}-parameters.json`,
  });
  document.body.append(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(link.href), 10_000);
}

// A parameter set from a JSON file into the edited column: {"values": {...}} (what "export"
// writes, a preset file) or an object of values; the parameters it leaves out keep theirs.
async function importValues(event) {
  const file = event.target.files[0];
  const problem = $("#editor-import-error");
  problem.textContent = "";
  if (!file) return;
  let values;
  try {
    const data = JSON.parse(await file.text());
    values = data && typeof data.values === "object" && data.values !== null ? data.values
      : data;
    if (typeof values !== "object" || values === null || Array.isArray(values)) {
      throw new Error("it holds no object of parameter values");
    }
    const unknown = Object.keys(values).filter((name) => !(name in editor.inputs));
    if (unknown.length) throw new Error(`unknown parameters: ${unknown.join(", ")}`);
  } catch (error) {
    problem.textContent = `${file.name} cannot be read: ${error.message}`;
    event.target.value = "";
    return;
  }
  for (const [name, value] of Object.entries(values)) editor.inputs[name].value = String(value);
  event.target.value = "";
  writeOverrides();
  markEdited();
  setStatus(`read ${Object.keys(values).length} values from ${file.name}`);
  await check();
}

function buildControls(container) {
  const button = (id, text, action) => {
    const made = element("button", { type: "button", id, textContent: text });
    made.addEventListener("click", action);
    return made;
  };
  const importInput = element("input", { type: "file", id: "editor-import",
    accept: ".json,application/json" });
  importInput.addEventListener("change", importValues);
  const nameInput = element("input", { id: "editor-name", size: 14, placeholder: "a new name" });
  nameInput.addEventListener("input", () => { $("#editor-name-error").textContent = ""; });
  container.replaceChildren(
    element("div", { className: "editor-toolbar" },
      button("editor-reset", "Reset to the preset", () => {
        for (const [name, input] of Object.entries(editor.inputs)) {
          input.value = shown(editor.preset.values[name]);
        }
        writeOverrides();
        markEdited();
        check();
      }),
      element("label", {}, "save as ", nameInput),
      button("editor-save", "Save", saveAs),
      element("span", { id: "editor-name-error", className: "field-error", role: "alert" }),
      button("editor-delete", "Delete this user preset", removePreset),
      button("editor-export", "Export JSON", exportValues),
      element("label", {}, "import JSON ", importInput),
      element("span", { id: "editor-import-error", className: "field-error", role: "alert" }),
      element("span", { id: "editor-status" })),
    element("table", { id: "editor-table" },
      element("thead", {}, element("tr", {}, ...["parameter", "meaning", "unit", "allowed",
        "preset", "edited", ""].map((text) => element("th", { textContent: text })))),
      element("tbody")));
}

// Start the editor in #editor once the form's preset list is there (dashboard.js starts it).
export async function startEditor(defaultPreset) {
  editor.default = defaultPreset;
  buildControls($("#editor"));
  presetSelect().addEventListener("change", () => loadPreset(presetSelect().value)
    .catch((error) => setStatus(messageOf(error))));  // (e.g. deleted by another client)
  overridesBox().addEventListener("input", () => {
    readOverrides();
    check();
  });
  await loadPreset(presetSelect().value);
}
