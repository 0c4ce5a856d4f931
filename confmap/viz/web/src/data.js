// Reads the map that view.html carries: the meta JSON and the base64 blob of typed arrays
// (docs/viewer.md, "The file's layout"). Anything missing or inconsistent is reported to the
// status and replaced by an empty layer, so the rest of the map still shows.

const kTypes = { f32: Float32Array, u32: Uint32Array };

export function readMeta(doc, status) {
  const el = doc.getElementById("confmap-meta");
  if (!el) {
    status.error("view.html: no confmap-meta element");
    return null;
  }
  try {
    const meta = JSON.parse(el.textContent);
    if (!meta || typeof meta !== "object") throw new Error("not an object");
    if (meta.format !== 1) status.error(`confmap-meta: format ${meta.format}, this viewer reads format 1`);
    return meta;
  } catch (e) {
    status.error(`confmap-meta: bad JSON: ${e.message}`);
    return null;
  }
}

export function decodeBase64(text) {
  const bin = atob(text.replace(/\s+/g, ""));
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
  return bytes.buffer;
}

function readBlob(doc, status) {
  const el = doc.getElementById("confmap-data");
  if (!el) {
    status.error("view.html: no confmap-data element");
    return null;
  }
  try {
    return decodeBase64(el.textContent);
  } catch (e) {
    status.error(`confmap-data: bad base64: ${e.message}`);
    return null;
  }
}

// One typed array per entry of meta.arrays, viewing the blob without a copy; null for an entry
// that is already reported as bad (or all of them when the blob is: one error says it).
export function makeArrays(specs, buffer, status) {
  const arrays = {};
  for (const [name, spec] of Object.entries(specs || {})) {
    const Type = spec && kTypes[spec.type];
    const { offset, length } = spec || {};
    arrays[name] = null;
    if (!buffer) {
      continue;
    } else if (!Type) {
      status.error(`array ${name}: unknown type ${spec && spec.type}`);
    } else if (!Number.isInteger(offset) || !Number.isInteger(length) || offset < 0 || length < 0 || offset % 4) {
      status.error(`array ${name}: bad offset ${offset} or length ${length}`);
    } else if (offset + 4 * length > buffer.byteLength) {
      status.error(`array ${name}: bytes ${offset}..${offset + 4 * length} outside the ${buffer.byteLength}-byte blob`);
    } else {
      arrays[name] = new Type(buffer, offset, length);
    }
  }
  return arrays;
}

// The named array when it has `length` elements (any multiple of `per` when length is null);
// otherwise an error and null. An absent array is an empty one; a bad one was reported.
function take(arrays, name, length, status, per = 1) {
  const a = arrays[name];
  if (a === null) return null;
  if (!a) return length ? fail(status, `array ${name}: missing (${length} elements expected)`) : null;
  if (length === null ? a.length % per === 0 : a.length === length) return a;
  const want = length === null ? `a multiple of ${per}` : String(length);
  return fail(status, `array ${name}: ${a.length} elements, ${want} expected`);
}

function fail(status, message) {
  status.error(message);
  return null;
}

function nanArray(n) {
  return new Float32Array(n).fill(NaN);
}

// A triangle's confidence is the mean of its vertices' (docs/viewer.md); used when the array is bad.
function meanTriangleConfidence(indices, vertexConfidence) {
  const out = new Float32Array(indices.length / 3);
  for (let t = 0; t < out.length; ++t) {
    const i = 3 * t;
    out[t] = (vertexConfidence[indices[i]] + vertexConfidence[indices[i + 1]] + vertexConfidence[indices[i + 2]]) / 3;
  }
  return out;
}

function maxIndex(indices) {
  let m = -1;
  for (let i = 0; i < indices.length; ++i) if (indices[i] > m) m = indices[i];
  return m;
}

function readMesh(arrays, status) {
  const empty = { positions: new Float32Array(0), confidence: new Float32Array(0), indices: new Uint32Array(0) };
  const positions = take(arrays, "mesh_positions", null, status, 3);
  const indices = take(arrays, "mesh_indices", null, status, 3);
  if (!positions || !indices || !indices.length) return { ...empty, triangleConfidence: new Float32Array(0) };
  const vertices = positions.length / 3;
  if (maxIndex(indices) >= vertices) {
    status.error(`array mesh_indices: an index beyond the ${vertices} vertices`);
    return { ...empty, triangleConfidence: new Float32Array(0) };
  }
  const confidence = take(arrays, "mesh_confidence", vertices, status) || nanArray(vertices);
  const triangleConfidence =
    take(arrays, "triangle_confidence", indices.length / 3, status) || meanTriangleConfidence(indices, confidence);
  return { positions, confidence, indices, triangleConfidence };
}

function readVoxels(arrays, status) {
  const positions = take(arrays, "voxel_positions", null, status, 3) || new Float32Array(0);
  const n = positions.length / 3;
  const field = (name) => take(arrays, name, n, status) || nanArray(n);
  return {
    positions,
    confidence: field("voxel_confidence"),
    weight: field("voxel_weight"),
    distance: field("voxel_distance"),
    distanceStd: field("voxel_distance_std"),
    observations: field("voxel_observations"),
  };
}

function readEsdf(meta, arrays, status) {
  const s = meta.esdf_slice;
  if (!s) return null;
  const ok = Number.isInteger(s.nx) && Number.isInteger(s.ny) && s.nx > 0 && s.ny > 0 && s.cell > 0;
  if (!ok) return fail(status, `meta.esdf_slice: bad grid ${JSON.stringify(s)}`);
  const values = take(arrays, "esdf_slice", s.nx * s.ny, status);
  if (!values) return null;
  return { nx: s.nx, ny: s.ny, x0: +s.x0, y0: +s.y0, cell: +s.cell, z: +s.z, maxDistance: +s.max_distance || 1, values };
}

function readScale(meta, status) {
  const s = meta.confidence_scale || {};
  if (Number.isFinite(s.min) && Number.isFinite(s.max)) return { min: s.min, max: s.max };
  status.error("meta.confidence_scale: missing; using 0..1");
  return { min: 0, max: 1 };
}

// Everything the viewer draws, from the page; null when the page has no usable meta.
export function loadData(doc, status) {
  const meta = readMeta(doc, status);
  if (!meta) return null;
  const arrays = makeArrays(meta.arrays, readBlob(doc, status), status);
  return {
    meta,
    title: String(meta.title || "map"),
    voxelSize: meta.voxel_size > 0 ? meta.voxel_size : 0.05,
    scale: readScale(meta, status),
    mesh: readMesh(arrays, status),
    voxels: readVoxels(arrays, status),
    trajectory: take(arrays, "trajectory", null, status, 3) || new Float32Array(0),
    esdf: readEsdf(meta, arrays, status),
  };
}
