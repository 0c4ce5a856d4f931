// The viewer: the map's layers in the view, the threshold and check boxes applied to them, picking,
// and the status and panel kept in step with every change.
import { Box3 } from "three";
import { buildEsdfSlice, buildMesh, buildPickMarker, buildTrajectory, buildVoxels } from "./layers.js";
import { kLayerNames, Panel } from "./panel.js";
import { Picker, countAtLeast, interpolateAt, nearestVoxel, onCanvasClick } from "./picking.js";
import { samplePoints } from "./framing.js";
import { binIndices, countBins } from "./plots.js";
import { View, createRenderer, createScene } from "./view.js";

const kBins = 20;
const finiteOrNull = (v) => (Number.isFinite(v) ? v : null);

export class Viewer {
  constructor(data, status) {
    this.data = data;
    this.status = status;
    this.threshold = 0;
    this.objects = {};
    this.available = { mesh: false, voxels: false, trajectory: false, esdf: false };
    this.layers = { ...this.available };
    this.shownVoxels = 0;
    this.view = null;
    this.panel = new Panel(data, {
      onThreshold: (t) => this.setMinConfidence(t),
      onLayer: (name, on) => this.setLayer(name, on),
      onResize: () => this.view && this.view.setCoveredLeft(this.panel.coveredWidth()),
      onResetView: () => this.resetView(),
    });
    status.listeners.push((errors) => this.panel.showErrors(errors));
    this.panel.showErrors(status.state.errors);
    if (!data) return;
    this.binOf = binIndices(data.voxels.confidence, data.scale, kBins);
    this.allBins = countBins(this.binOf, this.binOf.length, kBins);
    const renderer = createRenderer(status);
    if (renderer) this.buildScene(renderer);
  }

  buildScene(renderer) {
    const d = this.data;
    const scene = createScene();
    this.view = new View(renderer, scene, this.status);
    this.objects = {
      mesh: buildMesh(d.mesh, d.scale),
      voxels: buildVoxels(d.voxels, d.scale, d.voxelSize),
      trajectory: buildTrajectory(d.trajectory),
      esdf: buildEsdfSlice(d.esdf, renderer.capabilities.maxTextureSize, this.status),
    };
    for (const name of kLayerNames) {
      if (!this.objects[name]) continue;
      scene.add(this.objects[name]);
      this.available[name] = this.layers[name] = true;
    }
    this.marker = buildPickMarker(2 * d.voxelSize);
    scene.add(this.marker);
    this.picker = new Picker(this.view.camera, this.view.canvas, d.voxelSize);
    onCanvasClick(this.view.canvas, (e) => this.pickAt(e.clientX, e.clientY));
    this.view.setCoveredLeft(this.panel.coveredWidth());
    this.view.frame(samplePoints(this.framePoints()), this.mapBox());
  }

  // The box to frame: the mesh and voxels, or failing those whatever else the map has.
  mapBox() {
    const box = new Box3();
    const o = this.objects;
    for (const obj of [o.mesh, o.voxels]) if (obj) box.union(obj.geometry.boundingBox);
    if (box.isEmpty()) for (const obj of [o.trajectory, o.esdf]) if (obj) box.expandByObject(obj);
    return box;
  }

  // What the camera frames: the mesh's vertices and the voxels, or the other layers' points.
  framePoints() {
    const d = this.data;
    const main = [d.mesh.positions, d.voxels.positions].filter((a) => a.length);
    return main.length ? main : [d.trajectory];
  }

  // Applies the threshold, draws the first frame and reports whether the map is on screen.
  start(threshold) {
    this.setMinConfidence(threshold);
    if (!this.view) return;
    const ok = this.view.renderNow();
    if (ok) this.status.set({ ready: true });
  }

  // The camera back to the view it opened with (framed again for the window as it is now).
  resetView() {
    if (this.view) this.view.resetView();
  }

  setMinConfidence(t) {
    const v = Number(t);
    if (!Number.isFinite(v)) throw new TypeError(`setMinConfidence: ${t} is not a number`);
    this.threshold = Math.min(1, Math.max(0, v));
    this.apply();
  }

  setLayer(name, on) {
    if (!kLayerNames.includes(name)) throw new TypeError(`setLayer: no layer ${name} (${kLayerNames.join(", ")})`);
    this.layers[name] = Boolean(on) && this.available[name];
    this.apply();
  }

  // Puts the threshold and check boxes into the objects' draw ranges and visibility, then the
  // counts into the status and the panel.
  apply() {
    const d = this.data;
    if (!d) return;
    const o = this.objects;
    const triangles = countAtLeast(d.mesh.triangleConfidence, this.threshold);
    this.shownVoxels = countAtLeast(d.voxels.confidence, this.threshold);
    if (o.mesh) o.mesh.geometry.setDrawRange(0, 3 * triangles);
    if (o.voxels) o.voxels.geometry.setDrawRange(0, this.shownVoxels);
    for (const name of kLayerNames) if (o[name]) o[name].visible = this.layers[name];
    const shown = {
      triangles: o.mesh && this.layers.mesh ? triangles : 0,
      voxels: o.voxels && this.layers.voxels ? this.shownVoxels : 0,
    };
    this.status.set({
      triangles_shown: shown.triangles,
      voxels_shown: shown.voxels,
      min_confidence: this.threshold,
      layers: { ...this.layers },
    });
    this.panel.setThreshold(this.threshold);
    this.panel.setLayers(this.layers, this.available);
    this.panel.setCounts(shown, d);
    this.panel.setHistogram(this.allBins, countBins(this.binOf, this.shownVoxels, kBins), d.scale, this.threshold);
    if (this.view) this.view.requestRender();
  }

  // The voxel under the pixel: a hit on the mesh picks the nearest of all voxels (the threshold may
  // leave none shown, as voxels and mesh have confidences of their own) and reads the mesh's
  // confidence at the hit; failing the mesh, a shown voxel point is picked.
  pickAt(clientX, clientY) {
    const hit = this.picker.hit(clientX, clientY, [this.objects.mesh, this.objects.voxels]);
    if (!hit) return this.setPicked(-1);
    const v = this.data.voxels;
    if (hit.index >= 0) return this.setPicked(hit.index, null);
    const meshConfidence = hit.face ? interpolateAt(this.data.mesh.confidence, hit.face, hit.barycoord) : null;
    return this.setPicked(nearestVoxel(v.positions, v.positions.length / 3, hit.point), meshConfidence);
  }

  // index -1 clears the pick; meshConfidence: the mesh's at the click, null off the mesh.
  setPicked(index, meshConfidence = null) {
    const v = this.data.voxels;
    const picked =
      index < 0
        ? null
        : {
            index,
            position: [v.positions[3 * index], v.positions[3 * index + 1], v.positions[3 * index + 2]],
            confidence: finiteOrNull(v.confidence[index]),
            weight: finiteOrNull(v.weight[index]),
            distance: finiteOrNull(v.distance[index]),
            distance_std: finiteOrNull(v.distanceStd[index]),
            observations: finiteOrNull(v.observations[index]),
            mesh_confidence: meshConfidence,
          };
    if (this.marker) {
      this.marker.visible = picked !== null;
      if (picked) this.marker.position.fromArray(picked.position);
    }
    this.status.set({ picked });
    this.panel.setPicked(picked);
    if (this.view) this.view.requestRender();
  }
}
