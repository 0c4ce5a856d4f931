// The panel's two SVG plots: the sparsification curve and the confidence histogram.
import { cssColor } from "./colors.js";

const kNs = "http://www.w3.org/2000/svg";  // a namespace name, never loaded
const kW = 300;
const kH = 190;
const kM = { left: 46, right: 10, top: 10, bottom: 36 };  // margins for the axes' labels

export function svg(tag, attrs = {}, text = null) {
  const e = document.createElementNS(kNs, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
  if (text !== null) e.textContent = text;
  return e;
}

function plotFrame(xLabel, yLabel) {
  const root = svg("svg", { viewBox: `0 0 ${kW} ${kH}`, width: kW, height: kH, class: "cm-plot" });
  const x0 = kM.left;
  const y0 = kH - kM.bottom;
  root.appendChild(svg("line", { x1: x0, y1: y0, x2: kW - kM.right, y2: y0, class: "cm-axis" }));
  root.appendChild(svg("line", { x1: x0, y1: kM.top, x2: x0, y2: y0, class: "cm-axis" }));
  root.appendChild(svg("text", { x: (x0 + kW - kM.right) / 2, y: kH - 4, "text-anchor": "middle" }, xLabel));
  const yMid = (kM.top + y0) / 2;
  root.appendChild(svg("text", { x: 11, y: yMid, "text-anchor": "middle", transform: `rotate(-90 11 ${yMid})` }, yLabel));
  return root;
}

// Maps data coordinates onto the plot area.
function scaler(xMin, xMax, yMin, yMax) {
  const w = kW - kM.left - kM.right;
  const h = kH - kM.top - kM.bottom;
  return {
    x: (v) => kM.left + ((v - xMin) / (xMax - xMin || 1)) * w,
    y: (v) => kH - kM.bottom - ((v - yMin) / (yMax - yMin || 1)) * h,
  };
}

function tick(root, s, axis, value, label) {
  if (axis === "x") {
    const x = s.x(value);
    const y = kH - kM.bottom;
    root.appendChild(svg("line", { x1: x, y1: y, x2: x, y2: y + 4, class: "cm-axis" }));
    root.appendChild(svg("text", { x, y: y + 14, "text-anchor": "middle" }, label));
  } else {
    const y = s.y(value);
    root.appendChild(svg("line", { x1: kM.left - 4, y1: y, x2: kM.left, y2: y, class: "cm-axis" }));
    root.appendChild(svg("text", { x: kM.left - 6, y: y + 3, "text-anchor": "end" }, label));
  }
}

// A round step that gives two to five ticks up to max.
function niceStep(max) {
  const raw = max / 4;
  const p = Math.pow(10, Math.floor(Math.log10(raw || 1)));
  for (const m of [1, 2, 2.5, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

function polyline(xs, ys, s, cls) {
  const pts = [];
  for (let i = 0; i < Math.min(xs.length, ys.length); ++i) {
    if (Number.isFinite(xs[i]) && Number.isFinite(ys[i])) pts.push(`${s.x(xs[i]).toFixed(1)},${s.y(ys[i]).toFixed(1)}`);
  }
  return svg("polyline", { points: pts.join(" "), class: cls, fill: "none" });
}

function legendRow(root, i, cls, label) {
  // Top left, under the random line: the curves start low and meet the random line at the right.
  const x = kM.left + 10;
  const y = kM.top + 20 + 13 * i;
  root.appendChild(svg("line", { x1: x, y1: y - 3, x2: x + 16, y2: y - 3, class: cls }));
  root.appendChild(svg("text", { x: x + 20, y }, label));
}

// Mean error (mm) of the most confident fraction kept, with the oracle's and a random ranking's.
// meta.sparsification.random is the flat mean: a number, or a curve of equal values.
export function sparsificationPlot(sp) {
  const mm = (a) => Array.from(a || [], (v) => 1000 * v);
  const xs = Array.from(sp.fractions || []);
  const curve = mm(sp.curve);
  const optimal = mm(sp.optimal);
  const random = Array.isArray(sp.random) ? mm(sp.random) : xs.map(() => 1000 * sp.random);
  const yMax = Math.max(1e-6, ...[...curve, ...optimal, ...random].filter(Number.isFinite));
  const root = plotFrame("kept fraction", "mean error (mm)");
  const step = niceStep(yMax);
  const s = scaler(0, 1, 0, Math.max(yMax, step));
  for (const f of [0, 0.25, 0.5, 0.75, 1]) tick(root, s, "x", f, String(f));
  for (let v = 0; v <= yMax + 1e-9; v += step) tick(root, s, "y", v, String(+v.toPrecision(3)));
  root.appendChild(polyline(xs, random, s, "cm-random"));
  root.appendChild(polyline(xs, optimal, s, "cm-optimal"));
  root.appendChild(polyline(xs, curve, s, "cm-curve"));
  legendRow(root, 0, "cm-curve", "confidence");
  legendRow(root, 1, "cm-optimal", "oracle");
  legendRow(root, 2, "cm-random", "random");
  return root;
}

// Bin of each value (20 bins over the scale, the ends clamped into the end bins), NaN as 255.
export function binIndices(values, scale, bins) {
  const out = new Uint8Array(values.length);
  const span = scale.max - scale.min || 1;
  for (let i = 0; i < values.length; ++i) {
    const v = values[i];
    out[i] = Number.isNaN(v) ? 255 : Math.min(bins - 1, Math.max(0, Math.floor(((v - scale.min) / span) * bins)));
  }
  return out;
}

export function countBins(binOf, count, bins) {
  const h = new Array(bins).fill(0);
  for (let i = 0; i < count; ++i) if (binOf[i] !== 255) ++h[binOf[i]];
  return h;
}

// All voxels' counts as grey outlines, the shown ones filled in the scale's colours, and the
// threshold as a line.
export function histogramPlot(all, shown, scale, threshold) {
  const bins = all.length;
  const root = plotFrame("confidence", "voxels");
  const yMax = Math.max(1, ...all);
  const s = scaler(scale.min, scale.max, 0, yMax);
  const bw = s.x(scale.min + (scale.max - scale.min) / bins) - s.x(scale.min);
  for (let b = 0; b < bins; ++b) {
    const x = s.x(scale.min + ((scale.max - scale.min) * b) / bins);
    const mid = scale.min + ((scale.max - scale.min) * (b + 0.5)) / bins;
    const rect = (n, attrs) => svg("rect", { x: x + 0.5, y: s.y(n), width: Math.max(0.5, bw - 1), height: s.y(0) - s.y(n), ...attrs });
    root.appendChild(rect(all[b], { class: "cm-bar-all" }));
    if (shown[b]) root.appendChild(rect(shown[b], { fill: cssColor(mid, scale.min, scale.max) }));
  }
  tick(root, s, "x", scale.min, String(scale.min));
  tick(root, s, "x", scale.max, String(scale.max));
  tick(root, s, "y", yMax, String(yMax));
  if (threshold > scale.min && threshold <= scale.max) {
    const x = s.x(threshold);
    root.appendChild(svg("line", { x1: x, y1: kM.top, x2: x, y2: s.y(0), class: "cm-threshold" }));
  }
  return root;
}
