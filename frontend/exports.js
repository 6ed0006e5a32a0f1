// Downloads: every figure as PNG and SVG at publication size (two buttons on each plot's
// modebar), every result as JSON and CSV (the service's own documents: /jobs/{id}/result).
// The size and the text size are the project's (figure_style.js, from the core's
// bogie/studies/figure_style.py): the CLI's --html pages export at the same size.

import { getRaw } from "./api.js";
import { EXPORT } from "./figure_style.js";

// What a download is named after: the plot's id and the job it shows.
const names = {};
export function nameFigure(element, name) {
  names[element] = name;
}

// WebGL traces as SVG ones (the same data): for an SVG export, and for drawing in a browser
// without WebGL.
export const asSvg = (data) => data.map((trace) => (trace.type === "scattergl"
  ? { ...trace, type: "scatter" } : trace));

// The figure of a plot as it is shown (zoom included), at the export's size and text size.
// WebGL traces are drawn as SVG ones, so that an SVG stays vector throughout.
export function exportedFigure(gd) {
  const data = asSvg(gd.data);
  const layout = { ...gd.layout, width: EXPORT.width, height: EXPORT.height,
    font: { ...(gd.layout.font || {}), size: EXPORT.font_size } };
  return { data, layout };
}

// Download the plot `gd` as "png" (EXPORT.width x EXPORT.height pixels) or "svg" (vector, the
// same size in user units).
export function downloadFigure(gd, format) {
  const filename = `bogie-lab-${names[gd.id] || gd.id || "figure"}`;
  return Plotly.downloadImage(exportedFigure(gd), { format, filename, width: EXPORT.width,
    height: EXPORT.height });
}

const size = `${EXPORT.width}×${EXPORT.height}`;
const buttons = [
  { name: "png", title: `Download PNG (${size} px)`, icon: "camera",
    click: (gd) => downloadFigure(gd, "png") },
  { name: "svg", title: `Download SVG (vector, ${size})`, icon: "disk",
    click: (gd) => downloadFigure(gd, "svg") },
];

// The configuration of every plot of the page: Plotly's own picture button replaced by the two
// above (it exports one format, at the size shown on the page).
export function plotConfig() {
  return {
    responsive: true, displaylogo: false, modeBarButtonsToRemove: ["toImage"],
    modeBarButtonsToAdd: buttons.map((b) => ({ ...b, icon: Plotly.Icons[b.icon] })),
    toImageButtonOptions: { format: "png", width: EXPORT.width, height: EXPORT.height },
  };
}

// Save text as a file named `filename`.
export function saveText(text, type, filename) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const link = document.createElement("a");
  link.href = url;
  link.download = filename;
  document.body.append(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10_000);
}

// Download a job's result as the service gives it: "json" (the study's document) or "csv"
// (its points), byte for byte (fetched with the token, where the service has one).
export async function downloadResult(job, format) {
  const path = `/jobs/${job.id}/result${format === "csv" ? "?format=csv" : ""}`;
  const { text, type } = await getRaw(path);
  saveText(text, type, `${job.kind}-${job.id}.${format}`);
}

// Buttons [data-result=format] inside `container` download the result of `job()` (a function:
// the job shown when clicked; null: nothing to download).
export function resultButtons(container, job) {
  for (const button of container.querySelectorAll("[data-result]")) {
    button.addEventListener("click", () => {
      const shown = job();
      if (!shown) return;
      button.removeAttribute("title");
      downloadResult(shown, button.dataset.result).catch((error) => {
        button.title = `not saved: ${error.message}`;  // (e.g. the token, a deleted job)
        alert(`The ${button.dataset.result.toUpperCase()} could not be saved: ${error.message}`);
      });
    });
  }
}
