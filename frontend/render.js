// How the page draws a figure. Plotly's WebGL traces (scattergl) compile their shaders with
// `new Function`, which the page's Content-Security-Policy forbids (script-src 'self', no
// 'unsafe-eval'): there they draw nothing but a "WebGL is not supported" notice. Where the page
// refuses code generation, they are drawn as SVG traces (the same data; slower for very many
// points).

export const CODE_GENERATION = (() => {
  try {
    // eslint-disable-next-line no-new-func
    return new Function("return true")();
  } catch {
    return false;  // (an EvalError: the CSP is enforced)
  }
})();

// WebGL traces as SVG ones (the same data).
export const asSvg = (data) => data.map((trace) => (trace.type === "scattergl"
  ? { ...trace, type: "scatter" } : trace));

// The traces of a figure as this page can draw them.
export function drawable(data) {
  return CODE_GENERATION ? data : asSvg(data);
}
