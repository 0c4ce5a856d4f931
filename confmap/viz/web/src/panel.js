// The side panel: title, threshold and layer controls, legend, counts, the picked voxel, the run's
// figures and the two plots. It only shows state; the viewer owns it and calls back on input.
import { cssGradient } from "./colors.js";
import { histogramPlot, sparsificationPlot } from "./plots.js";

export const kLayerNames = ["mesh", "voxels", "trajectory", "esdf"];
const kLayerLabels = { mesh: "mesh", voxels: "voxels", trajectory: "camera path", esdf: "ESDF slice" };
const kPerFrameStages = ["rectify", "stereo", "confidence", "depth", "integration"];  // others run once
const kStageOrder = [...kPerFrameStages, "mesh", "esdf"];  // the pipeline's order; metrics.json sorts keys

// document.createElement with attributes and children (strings become text).
export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") e.className = v;
    else e.setAttribute(k, String(v));
  }
  for (const c of children) e.append(c);
  return e;
}

const isNum = (v) => typeof v === "number" && Number.isFinite(v);
const fixed = (v, d) => (isNum(v) ? v.toFixed(d) : "\u2013");
const count = (v) => (isNum(v) ? Math.round(v).toLocaleString("en-US") : "\u2013");

function section(title, ...children) {
  return el("div", { class: "cm-section" }, ...(title ? [el("h2", {}, title)] : []), ...children);
}

function table(rows) {
  return el("table", { class: "cm-table" }, ...rows.map(([k, v]) => el("tr", {}, el("td", {}, k), el("td", {}, v))));
}

// The run's figures from metrics.json, each row only where its key is there.
export function metricRows(m) {
  const rows = [];
  const add = (ok, label, value) => ok && rows.push([label, value]);
  add(isNum(m.frames), "frames", count(m.frames));
  add(isNum(m.fps), "frames per second", fixed(m.fps, 2));
  const stages = Object.entries(m.stage_ms || {});
  const rank = (k) => (kStageOrder.includes(k) ? kStageOrder.indexOf(k) : kStageOrder.length);
  stages.sort((a, b) => rank(a[0]) - rank(b[0]));
  for (const [stage, ms] of stages) {
    const perFrame = kPerFrameStages.includes(stage);
    add(isNum(ms), `${stage} time`, `${fixed(ms, ms < 10 ? 2 : 1)} ${perFrame ? "ms/frame" : "ms"}`);
  }
  add(isNum(m.accuracy_mean_m), "mean error", `${fixed(1000 * m.accuracy_mean_m, 2)} mm`);
  add(isNum(m.completeness), "completeness", fixed(m.completeness, 3));
  // An AUC in mm and, on a row of its own to keep the panel narrow, its ratio to a random ranking's.
  const auc = (key, label) => {
    const random = m[`${key}_random`];
    add(isNum(m[key]), label, `${fixed(1000 * m[key], 2)} mm`);
    add(isNum(m[key]) && isNum(random) && random > 0, `${label} / random`, fixed(m[key] / random, 2));
  };
  auc("map_confidence_auc", "map confidence AUC");
  auc("map_confidence_auc_all", "AUC, all voxels");
  add(isNum(m.mean_voxel_confidence), "mean voxel confidence", fixed(m.mean_voxel_confidence, 3));
  const map = m.map || {};
  // The thresholded map the run wrote (mesh.ply, surface_voxels.ply); the page carries all it saw.
  add(isNum(map.mesh_triangles), "triangles in mesh.ply", count(map.mesh_triangles));
  add(isNum(map.surface_voxels), "voxels in surface_voxels.ply", count(map.surface_voxels));
  return rows;
}

function legend(scale) {
  return section(
    "confidence",
    el("div", { class: "cm-bar", style: `background: ${cssGradient()}` }),
    el("div", { class: "cm-bar-labels" }, el("span", {}, `${scale.min} (least trusted)`), el("span", {}, `(most) ${scale.max}`)),
    el("div", { class: "cm-note" }, "mesh: mean pixel confidence; voxels: voxel confidence"),
  );
}

export class Panel {
  constructor(data, handlers) {
    this.data = data;
    this.handlers = handlers;
    this.root = el("div", { id: "confmap-panel" });
    this.errors = el("div", { class: "cm-errors", style: "display: none" });
    this.body = el("div", { class: "cm-body" }, this.errors);
    this.root.append(this.header(data ? data.title : "no map"), this.body);
    document.body.appendChild(this.root);
    if (data) this.build(data);
  }

  header(title) {
    const button = el("button", { type: "button", title: "hide or show the panel" }, "\u2039");
    button.addEventListener("click", () => {
      const collapsed = this.root.classList.toggle("cm-collapsed");
      button.textContent = collapsed ? "\u203a" : "\u2039";
      this.handlers.onResize();
    });
    return el("div", { class: "cm-head" }, el("h1", { title }, el("small", {}, "confmap view"), title), button);
  }

  build(data) {
    this.body.append(this.controls(), legend(data.scale));
    this.counts = el("div");
    this.picked = el("div", { class: "cm-note" }, "Click a surface to see its nearest surface voxel.");
    this.body.append(section("shown", this.counts), section("picked voxel", this.picked));
    const rows = metricRows(data.meta.metrics || {});
    if (rows.length) this.body.append(section("run", table(rows)));
    const sp = data.meta.sparsification;
    if (sp && sp.fractions && sp.fractions.length) this.body.append(section("sparsification", sparsificationPlot(sp)));
    this.histogram = el("div");
    this.body.append(section("voxel confidence", this.histogram));
    const help = "Left drag turns, right drag pans, the wheel zooms, a click picks.";
    this.body.append(section(null, el("div", { class: "cm-note" }, help)));
  }

  controls() {
    this.slider = el("input", { type: "range", id: "confmap-min-confidence", min: 0, max: 1, step: 0.01, value: 0 });
    this.sliderValue = el("output", { id: "confmap-min-confidence-value", for: "confmap-min-confidence" }, "0.00");
    this.slider.addEventListener("input", () => this.handlers.onThreshold(parseFloat(this.slider.value)));
    this.checks = {};
    const labels = kLayerNames.map((name) => {
      const box = el("input", { type: "checkbox", id: `confmap-layer-${name}` });
      box.addEventListener("change", () => this.handlers.onLayer(name, box.checked));
      this.checks[name] = box;
      return el("label", { for: box.id }, box, kLayerLabels[name]);
    });
    const row = el("div", { class: "cm-row" }, el("label", { for: this.slider.id }, "min"), this.slider, this.sliderValue);
    const reset = el("button", { type: "button", id: "confmap-reset-view", class: "cm-button", title: "back to the opening view" }, "reset view");
    reset.addEventListener("click", () => this.handlers.onResetView());
    const layers = el("div", { class: "cm-layers cm-section" }, ...labels);
    return section("confidence threshold", row, layers, el("div", { class: "cm-section" }, reset));
  }

  // Pixels of the window's left that the panel covers (the view centres the map beside it).
  coveredWidth() {
    return this.root.classList.contains("cm-collapsed") ? 0 : this.root.getBoundingClientRect().width;
  }

  showErrors(errors) {
    this.errors.style.display = errors.length ? "" : "none";
    this.errors.textContent = errors.join("\n");
  }

  setThreshold(t) {
    if (!this.slider) return;
    if (Math.abs(parseFloat(this.slider.value) - t) > 1e-9) this.slider.value = String(t);
    this.sliderValue.textContent = t.toFixed(2);
  }

  // A layer the map lacks is unchecked and greyed out.
  setLayers(layers, available) {
    if (!this.checks) return;
    for (const name of kLayerNames) {
      this.checks[name].checked = layers[name];
      this.checks[name].disabled = !available[name];
      this.checks[name].parentElement.classList.toggle("cm-absent", !available[name]);
    }
  }

  // What the threshold leaves, of what the page carries and of what the map holds.
  setCounts(shown, data) {
    if (!this.counts) return;
    const mesh = data.meta.mesh || {};
    const voxels = data.meta.voxels || {};
    const triangles = data.mesh.indices.length / 3;
    const voxelCount = data.voxels.positions.length / 3;
    const rows = [
      ["triangles", `${count(shown.triangles)} of ${count(triangles)}`],
      ["surface voxels", `${count(shown.voxels)} of ${count(voxelCount)}`],
    ];
    if (isNum(voxels.count_total) && voxels.count_total > voxelCount) rows.push(["voxels in the map", count(voxels.count_total)]);
    this.counts.replaceChildren(table(rows));
    if (mesh.decimated) {
      const note = `drawing ${count(triangles)} of ${count(mesh.triangles_total)} triangles (decimated)`;
      this.counts.append(el("div", { class: "cm-note" }, note));
    }
  }

  setHistogram(all, shown, scale, threshold) {
    if (this.histogram) this.histogram.replaceChildren(histogramPlot(all, shown, scale, threshold));
  }

  // picked: the status's picked voxel, or null.
  setPicked(p) {
    if (!this.picked) return;
    this.picked.classList.toggle("cm-note", !p);
    if (!p) {
      this.picked.replaceChildren("Click a surface to see its nearest surface voxel.");
      return;
    }
    const mm = (v) => (v === null ? "unknown" : `${fixed(1000 * v, 2)} mm`);
    const rows = [
      ["voxel", `#${p.index}`],
      ["position (m)", p.position.map((v) => v.toFixed(3)).join(", ")],
      ["voxel confidence", fixed(p.confidence, 3)],
      ["fusion weight", fixed(p.weight, 3)],
      ["stored distance", mm(p.distance)],
      ["distance spread", mm(p.distance_std)],
      ["observing frames", fixed(p.observations, 0)],
    ];
    if (p.mesh_confidence !== null) rows.splice(2, 0, ["mesh confidence here", fixed(p.mesh_confidence, 3)]);
    this.picked.replaceChildren(table(rows));
  }
}
