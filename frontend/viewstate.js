// The view in the page's address (its hash), so that a copied link opens the same view: the
// sweep shown, its shown direction, the analysed point (direction and speed), the time
// series' component, the compared sweeps, the continuation and the compared continuations.
// Pure but for read/write.
//
//   #sweep=<id>&shown=up&point=up:92.5&component=dpst&compare=<id>,<id>&continuation=<id>
//   &compare_continuations=<id>,<id>

const JOB = /^[0-9a-f]{32}$/;

// A view from the text of a hash (with or without its "#"); what is malformed is left out.
export function decodeView(text) {
  const query = new URLSearchParams(text.replace(/^#/, ""));
  const view = { sweep: null, shown: null, point: null, component: null, compare: [],
    continuation: null, compareContinuations: [] };
  const job = (value) => (value && JOB.test(value) ? value : null);
  view.sweep = job(query.get("sweep"));
  view.continuation = job(query.get("continuation"));
  if (["up", "down"].includes(query.get("shown"))) view.shown = query.get("shown");
  const point = /^(up|down):(.+)$/.exec(query.get("point") || "");
  if (point && Number.isFinite(Number(point[2]))) {
    view.point = { direction: point[1], speed: Number(point[2]) };
  }
  if (/^[a-z0-9_]+$/i.test(query.get("component") || "")) view.component = query.get("component");
  const jobs = (name) => (query.get(name) || "").split(",").filter((id) => JOB.test(id));
  view.compare = jobs("compare");
  view.compareContinuations = jobs("compare_continuations");
  return view;
}

// The hash of a view ("" for an empty one). Speeds are written as JavaScript writes numbers,
// which read back to the same number.
export function encodeView(view) {
  const query = new URLSearchParams();
  if (view.sweep) query.set("sweep", view.sweep);
  if (view.shown) query.set("shown", view.shown);
  if (view.point) query.set("point", `${view.point.direction}:${view.point.speed}`);
  if (view.component) query.set("component", view.component);
  if (view.compare && view.compare.length) query.set("compare", view.compare.join(","));
  if (view.continuation) query.set("continuation", view.continuation);
  if (view.compareContinuations && view.compareContinuations.length) {
    query.set("compare_continuations", view.compareContinuations.join(","));
  }
  const text = query.toString().replaceAll("%2C", ",").replaceAll("%3A", ":");
  return text ? `#${text}` : "";
}

export const readView = () => decodeView(window.location.hash);

// Put the view in the address without a new history entry (and without a hashchange event).
export function writeView(view) {
  const hash = encodeView(view);
  if (hash !== window.location.hash) {
    const { pathname, search } = window.location;
    window.history.replaceState(null, "", `${pathname}${search}${hash}`);
  }
}
