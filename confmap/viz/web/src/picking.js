// Clicking a surface: the nearest surface voxel to where the ray meets the shown mesh (or, failing
// that, the shown points), the mesh's confidence there, and the threshold's prefix counts both share.
import { Raycaster, Vector2, Vector3 } from "three";

const kClickSlopPx = 5;  // a press and release this close is a click; farther is a drag (orbit)

// Entries of a descending array that are >= t: the shown prefix. NaN sorts last and is never shown.
export function countAtLeast(descending, t) {
  let lo = 0;
  let hi = descending.length;
  while (lo < hi) {
    const mid = (lo + hi) >>> 1;
    if (descending[mid] >= t) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

// Calls onClick(event) for a primary-button press and release without a drag between.
export function onCanvasClick(canvas, onClick) {
  let down = null;
  canvas.addEventListener("pointerdown", (e) => {
    down = e.button === 0 ? { x: e.clientX, y: e.clientY, id: e.pointerId } : null;
  });
  canvas.addEventListener("pointerup", (e) => {
    const d = down;
    down = null;
    if (!d || d.id !== e.pointerId || e.button !== 0) return;
    if (Math.hypot(e.clientX - d.x, e.clientY - d.y) < kClickSlopPx) onClick(e);
  });
}

// Index of the voxel nearest p among the first `count` (brute force: a click is rare).
export function nearestVoxel(positions, count, p) {
  let best = -1;
  let bestD = Infinity;
  for (let i = 0; i < count; ++i) {
    const dx = positions[3 * i] - p.x;
    const dy = positions[3 * i + 1] - p.y;
    const dz = positions[3 * i + 2] - p.z;
    const d = dx * dx + dy * dy + dz * dz;
    if (d < bestD) {
      bestD = d;
      best = i;
    }
  }
  return best;
}

export class Picker {
  constructor(camera, canvas, voxelSize) {
    this.camera = camera;
    this.canvas = canvas;
    this.raycaster = new Raycaster();
    this.raycaster.params.Points.threshold = 0.75 * voxelSize;
  }

  // The first hit of the ray through the client pixel on a visible object, honouring its draw
  // range (three's raycast does): {point, index, face, barycoord} where index is a hit point's
  // vertex (-1 on a mesh) and face, barycoord the hit triangle's vertices and weights (null on
  // points), or null.
  hit(clientX, clientY, objects) {
    const r = this.canvas.getBoundingClientRect();
    const ndc = new Vector2(((clientX - r.left) / r.width) * 2 - 1, 1 - ((clientY - r.top) / r.height) * 2);
    this.raycaster.setFromCamera(ndc, this.camera);
    for (const object of objects) {
      if (!object || !object.visible || object.geometry.drawRange.count === 0) continue;
      const hits = this.raycaster.intersectObject(object, false);
      if (!hits.length) continue;
      const h = hits[0];
      const onMesh = !object.isPoints && h.face && h.barycoord;
      return {
        point: new Vector3().copy(h.point),
        index: object.isPoints ? h.index : -1,
        face: onMesh ? [h.face.a, h.face.b, h.face.c] : null,
        barycoord: onMesh ? [h.barycoord.x, h.barycoord.y, h.barycoord.z] : null,
      };
    }
    return null;
  }
}

// The per-vertex values interpolated at a hit on a triangle (barycentric); null for any NaN.
export function interpolateAt(values, face, barycoord) {
  let v = 0;
  for (let k = 0; k < 3; ++k) v += barycoord[k] * values[face[k]];
  return Number.isFinite(v) ? v : null;
}
