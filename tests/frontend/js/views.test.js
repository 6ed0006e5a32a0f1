// The pure parts of the dashboard's views: known answers (tests/frontend/test_views.py checks
// the ones the core declares too, against the core, in chromium).
import assert from "node:assert/strict";
import { test } from "node:test";

import { attractorsFigure, basinFigure, changeLabel, COLOURS, mapFigure, spectrumLabels, spectrumTitle,
  transitions,
  twoLines, unitOf } from "../../../frontend/views.js";

const periodic = (points, symmetric, amplitude) => ({ kind: "periodic", points, symmetric,
  amplitude });

test("a change of motion is named by what changed", () => {
  assert.equal(changeLabel(periodic([1, 1], true, 5), periodic([2, 2], true, 5)),
    "period doubling 1 -> 2");
  assert.equal(changeLabel(periodic([1, 1], true, 5), periodic([1, 1], false, 5)),
    "symmetry breaking");
  assert.equal(changeLabel(periodic([1, 1], true, 5), periodic([1, 1], true, 9)),
    "amplitude jump (fold or coexisting attractor)");
  assert.equal(changeLabel(periodic([1, 1], true, 5), periodic([1, 1], true, 5.5)), null);
  assert.equal(changeLabel({ kind: "stationary", points: null, symmetric: null, amplitude: 0 },
    periodic([1, 1], true, 5)), "onset of oscillation (Hopf or jump to a cycle)");
});

test("the marks lie halfway between the speeds whose motion differs", () => {
  const records = [80, 81, 82].map((speed, k) => ({ speed,
    classification: periodic([1, 1], k < 2, 5) }));
  const marks = transitions(records);
  assert.equal(marks.length, 1);
  assert.equal(marks[0].speed, 81.5);
  assert.equal(marks[0].text, "81 → 82 m/s: symmetry breaking");
});

test("a line spectrum is labelled by its harmonics, a broadband one not at all", () => {
  const peaks = [1, 3, 5].map((n) => ({ frequency: 2 * n, power: 1 / n, harmonic: n }));
  const spectrum = { component: "yt", peaks, broadband: false, base_frequency: 2,
    dominant_frequency: 2 };
  assert.deepEqual(spectrumLabels(spectrum).map((l) => l.text), ["f0", "3f0", "5f0"]);
  assert.deepEqual(spectrumLabels({ ...spectrum, broadband: true }), []);
  const title = spectrumTitle(spectrum);
  assert.equal(title, "Power spectrum of yt: dominant 2.000 Hz, line spectrum, f0 = 2.000 Hz");
  assert.equal(twoLines(title).replace("<br>", " "), title);
  assert.equal(twoLines(title).split("<br>").length, 2);
});

test("lengths show in mm, angles in mrad, rates per second", () => {
  assert.deepEqual(["yt", "psw1", "dyw2", "dpht"].map(unitOf), ["mm", "mrad", "mm/s", "mrad/s"]);
});

test("a critical-speed map draws each speed it has against the parameter, in order", () => {
  const point = (value, fold) => ({ type: "map_point", parameter: "k0", unit: "N/m", value,
    hopf_speed: 90, fold_speed: fold, unreached: {} });
  const figure = mapFigure([point(3, 75), point(1, null), point(2, 74.8)]);
  assert.deepEqual(figure.data.map((t) => t.name), ["V_A", "V_C"]);
  assert.deepEqual(figure.data[1].x, [1, 2, 3]);
  assert.deepEqual(figure.data[1].y, [null, 74.8, 75]);
  assert.equal(figure.layout.title.text, "Critical speeds against k0");
  assert.equal(figure.layout.xaxis.title.text, "k0 [N/m]");
  const curve = [1, 1.5].map((value) => ({ type: "hopf_curve", parameter: "k0", unit: "N/m",
    value, hopf_speed: 90 }));
  const gh = { type: "generalised_hopf", parameter: "k0", value: 1.2, hopf_speed: 90 };
  const continued = mapFigure([...curve, gh, point(1, 74)]);
  assert.deepEqual(continued.data.map((t) => t.name),
    ["V_A (continued)", "generalised Hopf", "V_A", "V_C"]);
  assert.deepEqual(continued.data[1].text, ["GH"]);
  const fold = [1, 1.5].map((value) => ({ type: "fold_curve", parameter: "k0", unit: "N/m",
    value, speed: 74 }));
  const grazing = { ...fold[0], type: "grazing_curve", speed: 74.01 };
  const cusp = { type: "cusp", curve: "fold", parameter: "k0", value: 1.6, speed: 74.2 };
  const crossing = { type: "double_hopf", kind: "zero_hopf", value: 1.1, hopf_speed: 91 };
  const meets = { type: "curve_grazing", kind: "grazing_fold", curve: "fold", value: 1.3,
    speed: 74.1 };
  const pitchfork = { type: "curve_crossing", kind: "fold_symmetry_breaking", curve: "fold",
    value: 1.4, speed: 74.15 };
  const other = { ...pitchfork, kind: "symmetry_breaking_symmetry_breaking", value: 1.45 };
  const turn = { type: "curve_turn", curve: "branch_point", value: 1.5, speed: 85.2 };
  const ended = mapFigure([...fold, grazing, cusp, crossing, meets, pitchfork, other, turn,
    point(1, 74)]);
  assert.deepEqual(ended.data.map((t) => t.name), ["double Hopf", "a curve meets a flange",
    "cusp of cycles", "a curve turns back", "another multiplier crosses", "V_C (continued)",
    "V_G (continued)", "V_A", "V_C"]);
  assert.deepEqual(ended.data[3].text, ["turn"]);
  assert.deepEqual(ended.data[4].text, ["fold-pitchfork", "symmetry-breaking-symmetry-breaking"]);
  assert.deepEqual(ended.data[0].text, ["ZH"]);
  assert.deepEqual(ended.data[1].text, ["grazing-fold"]);
  assert.deepEqual([ended.data[2].x, ended.data[2].y, ended.data[2].text], [[1.6], [74.2], ["cusp"]]);
  // The later grazings' curves, each a line of its own (G2 after G).
  const later = fold.map((p) => ({ ...p, type: "grazing_curve", order: 2, speed: 81.9 }));
  const strikes = mapFigure([grazing, ...later]);
  assert.deepEqual(strikes.data.map((t) => t.name), ["V_G (continued)", "V_G2 (continued)"]);
  assert.deepEqual(strikes.data[1].y, [81.9, 81.9]);
});

test("an attractor map draws the attractors' resultant diagram, their basins under it", () => {
  const attractor = (name, label, fraction, section1, section2) => ({ name, label, fraction,
    standard_error: 0.01, amplitude: { yt: 0.004, yw1: 0.009 }, section1, section2 });
  const speed = (value, attractors, unresolved) => ({ type: "speed_attractors", speed: value,
    starts: 10, attractors, unresolved });
  const rest = attractor("a1", "stationary", 0.4, [[0, 0]], [[0, 0]]);
  const cycle = (s) => attractor("a2", "periodic 1/1, asymmetric pair", s, [[0.001, 0.008]],
    [[0.001, 0.007]]);
  const figure = attractorsFigure([speed(80, [rest, cycle(0.5)], 1), speed(85, [cycle(1)], 0)]);
  assert.deepEqual(figure.data.map((t) => t.name), ["Σ1", "R(Σ2)",
    "a1: stationary", "a2: periodic 1/1, asymmetric pair", "unresolved"]);
  const [sigma1, sigma2, , basin] = figure.data;
  assert.deepEqual(sigma1.x, [80, 80, 85]);
  assert.deepEqual(sigma1.y.map((y) => Math.round(y * 10) / 10), [0, 8, 8]);  // (yw1, in mm)
  assert.deepEqual(sigma2.y.map((y) => Math.round(y * 10) / 10), [0, 7, 7]);
  assert.deepEqual(sigma1.marker.symbol, ["circle", "square", "square"]);
  assert.deepEqual([sigma1.marker.color, sigma2.marker.color], [COLOURS["up-1"], COLOURS["up-2"]]);
  assert.deepEqual(basin.x, [80, 85]);
  assert.deepEqual(basin.y, [0.5, 1]);
  assert.equal(basin.yaxis, "y2");
  assert.equal(basin.marker.symbol, "square");
  assert.deepEqual(figure.data[4].y, [0.1, 0]);
  assert.equal(figure.layout.yaxis.title.text, "yw1 on Σ1 and R(Σ2) [mm]");
});

test("a basin image colours each cell by its attractor, unresolved apart", () => {
  const records = [
    { type: "basin_attractor", name: "a1", label: "stationary" },
    { type: "basin_row", row: 1, y: 0.01, cells: ["a1", null] },
    { type: "basin_row", row: 0, y: -0.01, cells: ["a2", "a1"] },
    { type: "basin_attractor", name: "a2", label: "periodic 1/1, symmetric" },
  ];
  const settings = { x: "yw1", x_from: -0.01, x_to: 0.01, y: "yt", resolution: 2, speed: 80 };
  const [heatmap] = basinFigure(records, settings).data;
  assert.deepEqual(heatmap.x, [-0.01, 0.01]);
  assert.deepEqual(heatmap.y, [-0.01, 0.01]);
  assert.deepEqual(heatmap.z, [[2, 1], [1, 0]]);
  assert.deepEqual(heatmap.colorbar.ticktext,
    ["unresolved", "a1: stationary", "a2: periodic 1/1, symmetric"]);
  assert.equal(heatmap.colorscale.length, 6);
});
