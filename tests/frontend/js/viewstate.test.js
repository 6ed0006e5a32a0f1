// The view in the page's address: written and read back the same, malformed parts left out.
import assert from "node:assert/strict";
import { test } from "node:test";

import { decodeView, encodeView } from "../../../frontend/viewstate.js";

const A = "0123456789abcdef0123456789abcdef";
const B = "fedcba9876543210fedcba9876543210";

test("a view reads back as it was written", () => {
  const view = { sweep: A, shown: "down", point: { direction: "down", speed: 92.55 },
    component: "dpst", compare: [A, B], continuation: B, compareContinuations: [B] };
  assert.deepEqual(decodeView(encodeView(view)), view);
  assert.equal(encodeView({ compare: [], compareContinuations: [] }), "");
});

test("a malformed part of a link is left out, the rest kept", () => {
  const view = decodeView(`#sweep=${A}&shown=sideways&point=up:fast&compare=${B},nope`);
  assert.equal(view.sweep, A);
  assert.equal(view.shown, null);
  assert.equal(view.point, null);
  assert.deepEqual(view.compare, [B]);
});
