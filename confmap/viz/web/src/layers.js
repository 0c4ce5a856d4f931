// The map's three.js objects: the confidence-coloured mesh and voxels, the camera path, the ESDF
// slice and the picked voxel's marker. Each is null when the map has nothing for it.
import {
  BoxGeometry,
  BufferAttribute,
  BufferGeometry,
  DataTexture,
  DoubleSide,
  EdgesGeometry,
  Group,
  Line,
  LineBasicMaterial,
  LineSegments,
  Mesh,
  MeshBasicMaterial,
  MeshLambertMaterial,
  NearestFilter,
  PlaneGeometry,
  Points,
  PointsMaterial,
  RGBAFormat,
  SRGBColorSpace,
  UnsignedByteType,
} from "three";
import { linearColors, vibgyor } from "./colors.js";

const kTrajectoryColor = 0xb34700;  // dark orange: apart from the scale's hues and the grey floor
const kEsdfAlpha = 200;             // of 255: the slice is semi-opaque so the mesh shows through

export function buildMesh(mesh, scale) {
  if (!mesh.indices.length) return null;
  const geometry = new BufferGeometry();
  geometry.setAttribute("position", new BufferAttribute(mesh.positions, 3));
  geometry.setAttribute("color", new BufferAttribute(linearColors(mesh.confidence, scale), 3));
  geometry.setIndex(new BufferAttribute(mesh.indices, 1));
  geometry.computeVertexNormals();
  geometry.computeBoundingBox();
  geometry.computeBoundingSphere();
  const material = new MeshLambertMaterial({ vertexColors: true, side: DoubleSide });
  return new Mesh(geometry, material);
}

// Square points: three scales `size` by half the viewport height over depth, which makes them
// about 0.4 of a voxel across (tan of half the 45-degree fov), so the shaded mesh shows between.
export function buildVoxels(voxels, scale, voxelSize) {
  if (!voxels.positions.length) return null;
  const geometry = new BufferGeometry();
  geometry.setAttribute("position", new BufferAttribute(voxels.positions, 3));
  geometry.setAttribute("color", new BufferAttribute(linearColors(voxels.confidence, scale), 3));
  geometry.computeBoundingBox();
  geometry.computeBoundingSphere();
  const material = new PointsMaterial({ size: voxelSize, sizeAttenuation: true, vertexColors: true });
  return new Points(geometry, material);
}

export function buildTrajectory(positions) {
  if (positions.length < 6) return null;  // a path needs two poses
  const geometry = new BufferGeometry();
  geometry.setAttribute("position", new BufferAttribute(positions, 3));
  return new Line(geometry, new LineBasicMaterial({ color: kTrajectoryColor }));
}

// RGBA cells: unknown transparent, inside (negative) black, else the scale over 0..max_distance.
function esdfPixels(esdf) {
  const px = new Uint8Array(4 * esdf.values.length);
  for (let i = 0; i < esdf.values.length; ++i) {
    const d = esdf.values[i];
    if (Number.isNaN(d)) continue;  // alpha 0
    const c = d < 0 ? [0, 0, 0] : vibgyor(d, 0, esdf.maxDistance);
    px.set([Math.round(c[0]), Math.round(c[1]), Math.round(c[2]), kEsdfAlpha], 4 * i);
  }
  return px;
}

// A plane over the slice's cells at its height; row j of the texture (v up) is y0 + j*cell, as the
// array is x fastest.
export function buildEsdfSlice(esdf, maxTextureSize, status) {
  if (!esdf) return null;
  if (esdf.nx > maxTextureSize || esdf.ny > maxTextureSize) {
    status.error(`ESDF slice ${esdf.nx}x${esdf.ny} exceeds this GPU's ${maxTextureSize}-texel textures; not shown`);
    return null;
  }
  const texture = new DataTexture(esdfPixels(esdf), esdf.nx, esdf.ny, RGBAFormat, UnsignedByteType);
  texture.colorSpace = SRGBColorSpace;
  texture.magFilter = texture.minFilter = NearestFilter;
  texture.generateMipmaps = false;
  texture.needsUpdate = true;
  const w = esdf.nx * esdf.cell;
  const h = esdf.ny * esdf.cell;
  const material = new MeshBasicMaterial({ map: texture, transparent: true, side: DoubleSide, depthWrite: false });
  const plane = new Mesh(new PlaneGeometry(w, h), material);
  plane.position.set(esdf.x0 + w / 2, esdf.y0 + h / 2, esdf.z);
  return plane;
}

// The picked voxel: a wire cube of the given size and a fixed-size dot (black on white), drawn over
// everything so the pick shows wherever it is and at any zoom. Transparent (though opaque) so that
// three draws them after the semi-opaque ESDF slice, which would otherwise tint them.
export function buildPickMarker(size) {
  const marker = new Group();
  const edges = new EdgesGeometry(new BoxGeometry(size, size, size));
  marker.add(new LineSegments(edges, new LineBasicMaterial({ color: 0x000000, depthTest: false, transparent: true })));
  const dot = new BufferGeometry();
  dot.setAttribute("position", new BufferAttribute(new Float32Array(3), 3));
  for (const [px, color] of [[11, 0xffffff], [7, 0x000000]]) {
    const m = new PointsMaterial({ size: px, sizeAttenuation: false, color, depthTest: false, transparent: true });
    marker.add(new Points(dot, m));
  }
  marker.children.forEach((c, i) => (c.renderOrder = 10 + i));
  marker.visible = false;
  return marker;
}
