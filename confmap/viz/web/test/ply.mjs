// A small PLY reader for the viewer's test: the vertex element of a binary little-endian or ASCII
// file (confmap's surface_voxels.ply), as one array of numbers per property.
import { readFileSync } from "node:fs";

const kSizes = { char: 1, uchar: 1, int8: 1, uint8: 1, short: 2, ushort: 2, int16: 2, uint16: 2,
  int: 4, uint: 4, int32: 4, uint32: 4, float: 4, float32: 4, double: 8, float64: 8 };

function readScalar(view, offset, type) {
  switch (type) {
    case "char": case "int8": return view.getInt8(offset);
    case "uchar": case "uint8": return view.getUint8(offset);
    case "short": case "int16": return view.getInt16(offset, true);
    case "ushort": case "uint16": return view.getUint16(offset, true);
    case "int": case "int32": return view.getInt32(offset, true);
    case "uint": case "uint32": return view.getUint32(offset, true);
    case "float": case "float32": return view.getFloat32(offset, true);
    default: return view.getFloat64(offset, true);
  }
}

// The header's lines, the byte where the body starts, its format, elements and origin comment.
function parseHeader(bytes, path) {
  const head = Buffer.from(bytes.subarray(0, Math.min(bytes.length, 1 << 16))).toString("latin1");
  const m = /end_header\r?\n/.exec(head);
  if (!head.startsWith("ply") || !m) throw new Error(`${path}: not a PLY file (no ply magic or end_header)`);
  const header = { bodyStart: m.index + m[0].length, format: null, elements: [], origin: [0, 0, 0] };
  for (const line of head.slice(0, m.index).split(/\r?\n/)) {
    const w = line.trim().split(/\s+/);
    if (w[0] === "format") header.format = w[1];
    else if (w[0] === "element") header.elements.push({ name: w[1], count: Number(w[2]), properties: [] });
    else if (w[0] === "property" && header.elements.length) {
      const p = w[1] === "list" ? { list: true, countType: w[2], type: w[3], name: w[4] } : { type: w[1], name: w[2] };
      if (!p.list && !kSizes[p.type]) throw new Error(`${path}: unknown property type ${p.type}`);
      header.elements[header.elements.length - 1].properties.push(p);
    } else if (w[0] === "comment" && w[1] === "origin") header.origin = w.slice(2, 5).map(Number);
  }
  if (header.format !== "binary_little_endian" && header.format !== "ascii")
    throw new Error(`${path}: PLY format ${header.format} is not supported`);
  return header;
}

function columns(element) {
  const out = {};
  for (const p of element.properties) out[p.name] = new Float64Array(element.count);
  return out;
}

function readBinaryVertices(bytes, header, path) {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  let offset = header.bodyStart;
  for (const e of header.elements) {
    if (e.properties.some((p) => p.list)) throw new Error(`${path}: list property before the vertices`);
    const stride = e.properties.reduce((s, p) => s + kSizes[p.type], 0);
    if (e.name !== "vertex") {
      offset += stride * e.count;
      continue;
    }
    if (offset + stride * e.count > bytes.length) throw new Error(`${path}: file shorter than its ${e.count} vertices`);
    const out = columns(e);
    for (let i = 0; i < e.count; ++i) {
      for (const p of e.properties) {
        out[p.name][i] = readScalar(view, offset, p.type);
        offset += kSizes[p.type];
      }
    }
    return { count: e.count, ...out };
  }
  throw new Error(`${path}: no vertex element`);
}

function readAsciiVertices(bytes, header, path) {
  const lines = Buffer.from(bytes.subarray(header.bodyStart)).toString("latin1").split(/\r?\n/);
  let line = 0;
  for (const e of header.elements) {
    if (e.name !== "vertex") {
      line += e.count;
      continue;
    }
    const out = columns(e);
    for (let i = 0; i < e.count; ++i, ++line) {
      const w = (lines[line] || "").trim().split(/\s+/).map(Number);
      if (w.length < e.properties.length) throw new Error(`${path}: vertex ${i} has too few values`);
      e.properties.forEach((p, k) => (out[p.name][i] = w[k]));
    }
    return { count: e.count, ...out };
  }
  throw new Error(`${path}: no vertex element`);
}

// {count, origin, x, y, z, <property>...}: coordinates as stored (relative to origin).
export function readPlyVertices(path) {
  const bytes = new Uint8Array(readFileSync(path));
  const header = parseHeader(bytes, path);
  const v = header.format === "ascii" ? readAsciiVertices(bytes, header, path) : readBinaryVertices(bytes, header, path);
  for (const name of ["x", "y", "z"]) if (!v[name]) throw new Error(`${path}: vertices have no ${name}`);
  return { origin: header.origin, ...v };
}
