// Forms derived from the service's study declarations (GET /api/v1/studies): an input per
// option with the value a form starts from, read back as a request. The defaults, bounds and
// help texts are the core's (the study's options model); nothing is repeated here.

const numberTypes = ["number", "integer"];

// The option's schema, without the null of an optional value.
function core(schema) {
  const choices = (schema.anyOf || []).filter((s) => s.type !== "null");
  return choices.length === 1 ? { ...schema, ...choices[0] } : schema;
}

function kindOf(option) {
  const schema = core(option.schema);
  if (schema.enum) return "choice";
  if (schema.type === "boolean") return "flag";
  if (numberTypes.includes(schema.type)) return "number";
  if (schema.type === "array" && schema.items && schema.items.enum) return "names";
  if (schema.type === "object" && !schema.$ref) return "assignments";
  if (schema.type === "string") return "text";
  return "json";
}

// How a value is shown in its input, and read back.
const shown = {
  choice: (v) => String(v ?? ""),
  flag: (v) => Boolean(v),
  number: (v) => (v === null || v === undefined ? "" : String(v)),
  names: (v) => (v || []).join(","),
  assignments: (v) => Object.entries(v || {}).map(([k, x]) => `${k}=${x}`).join(","),
  text: (v) => v ?? "",
  json: (v) => (v === null || v === undefined ? "" : JSON.stringify(v)),
};
const read = {
  choice: (text) => text,
  number: (text) => Number(text),
  names: (text) => text.split(",").map((s) => s.trim()).filter(Boolean),
  assignments: (text) => Object.fromEntries(text.split(",").map((s) => s.trim()).filter(Boolean)
    .map((item) => { const [k, x] = item.split("="); return [k.trim(), Number(x)]; })),
  text: (text) => text,
  json: (text) => JSON.parse(text),
};

// Set the inputs of a form (built by buildForm or layoutForm) to the options of a request
// (those it has).
export function fillValues(form, study, values) {
  for (const option of study.options) {
    const input = form.querySelector(`[data-option="${option.name}"]`)
      || (form.elements && form.elements[option.name]);
    if (!input || !(option.name in values)) continue;
    const kind = kindOf(option);
    if (kind === "flag") input.checked = shown.flag(values[option.name]);
    else input.value = shown[kind](values[option.name]);
  }
}

// Build the inputs of every option of ``study`` into ``container``.
export function buildForm(container, study) {
  container.replaceChildren(...study.options.map((option) => {
    const label = document.createElement("label");
    label.title = option.description;
    label.append(`${option.name.replaceAll("_", " ")} `, inputOf(option, option.example));
    return label;
  }));
}

// The layout hints of an option (its schema's x-form, bogie.studies.options.form), or null.
const hintsOf = (option) => option.schema["x-form"] || null;

// One input of an option, named and marked as the option (fillValues and readForm find it by
// that), starting from ``value``; ``choices``: the words of a choice's values, in their order.
function inputOf(option, value, choices = null) {
  const kind = kindOf(option);
  const schema = core(option.schema);
  let input;
  if (kind === "choice") {
    input = document.createElement("select");
    const words = choices || Object.fromEntries(schema.enum.map((v) => [v, v]));
    input.append(...Object.entries(words).map(([v, text]) => new Option(text, v)));
  } else if (kind === "json") {
    input = document.createElement("textarea");
    input.rows = 2;
  } else {
    input = document.createElement("input");
    input.type = kind === "flag" ? "checkbox" : kind === "number" ? "number" : "text";
    if (kind === "number") {
      input.step = "any";
      // (the bounds the core checks; an exclusive one the service's 422 explains)
      if (schema.minimum !== undefined) input.min = String(schema.minimum);
      if (schema.maximum !== undefined) input.max = String(schema.maximum);
    }
  }
  input.name = option.name;
  input.dataset.option = option.name;
  input.dataset.kind = kind;
  input.dataset.example = shown[kind](option.example);
  if (kind === "flag") input.checked = shown.flag(value);
  else input.value = shown[kind](value);
  if (!option.required && kind !== "flag") {
    input.placeholder = option.default === null ? "none" : shown[kind](option.default);
  }
  return input;
}

// Lay out a study's form in ``container``: the options with layout hints, in their order,
// each with its label, in rows by the hint's row, starting from the hint's value (else the
// option's example). The words, the rows and the values are the core's.
export function layoutForm(container, study) {
  const rows = new Map();
  for (const option of study.options.filter(hintsOf)) {
    const hints = hintsOf(option);
    const label = document.createElement("label");
    label.title = option.description;
    label.append(`${hints.label} `, inputOf(option, hints.start ?? option.example,
      hints.choices || null));
    if (!rows.has(hints.row)) rows.set(hints.row, []);
    rows.get(hints.row).push(label);
  }
  container.replaceChildren(...[...rows.keys()].sort((a, b) => a - b).map((row) => {
    const div = document.createElement("div");
    div.className = "row";
    div.append(...rows.get(row));
    return div;
  }));
}

// The request of a built form: every filled input (an empty one leaves the default). Text
// that cannot be read raises an Error naming the option, with the form it takes.
export function readForm(container, kind) {
  const spec = { kind };
  for (const input of container.querySelectorAll("[data-option]")) {
    const type = input.dataset.kind, name = input.dataset.option;
    if (type === "flag") {
      spec[name] = input.checked;
    } else if (input.value.trim() !== "") {
      try {
        spec[name] = read[type](input.value);
      } catch {
        throw new Error(`${name}: not valid JSON; for example ${input.dataset.example}`);
      }
    }
  }
  return spec;
}
