// The first start after an install compiles the numba kernels before any job can run (how long
// depends on the machine and its load: no guess is shown): while the health check says they
// are warming, a line under the header says so, with the seconds so far and the groups of
// kernels compiled (the integrator's, which the jobs wait for, is one group: the bar cannot
// say how far within it); it goes once they are ready. Jobs submitted meanwhile wait queued.

const HEALTH = "/api/v1/health";
const POLL_MS = 500;

function banner() {
  const element = document.createElement("div");
  element.id = "kernels-warming";
  element.className = "kernels-warming";
  element.setAttribute("role", "status");
  element.hidden = true;
  const text = document.createElement("span");
  const progress = document.createElement("progress");  // no value: it moves, how far unknown
  element.append(text, progress);
  document.querySelector("header").after(element);
  return { element, text, progress };
}

// Poll the health check until the kernels are ready (or the service reports none: the
// Dask backend compiles on its workers when first used).
export function watchKernels() {
  const { element, text } = banner();
  const poll = async () => {
    let kernels = null;
    try {
      const response = await fetch(HEALTH, { cache: "no-store" });
      kernels = (await response.json()).kernels;
    } catch {
      setTimeout(poll, 4 * POLL_MS);  // the server is not answering yet: ask again
      return;
    }
    if (!kernels || kernels.state !== "warming") {
      element.hidden = true;
      return;
    }
    text.textContent = "Preparing the compiled kernels, first start only: " +
      `${Math.round(kernels.seconds)} s so far, ${kernels.done} of ${kernels.total} groups ` +
      "ready. Jobs submitted now start once the integrator's are.";
    element.hidden = false;
    setTimeout(poll, POLL_MS);
  };
  poll();
}

watchKernels();
