// The VIBGYOR confidence scale (violet: least trusted, red: most) shared by the mesh, the voxels,
// the ESDF slice, the legend and the histogram, so every view of a value shows the same colour.

export const kStops = [
  [148, 0, 211],  // violet
  [75, 0, 130],   // indigo
  [0, 0, 255],    // blue
  [0, 255, 0],    // green
  [255, 255, 0],  // yellow
  [255, 127, 0],  // orange
  [255, 0, 0],    // red
];
const kGrey = [128, 128, 128];  // NaN: no confidence

// The scale's sRGB colour (0..255 per channel) of value on min..max, linearly interpolated over
// six equal segments and clamped at the ends.
export function vibgyor(value, min, max) {
  if (Number.isNaN(value)) return kGrey;
  let t = max > min ? (value - min) / (max - min) : value >= max ? 1 : 0;
  t = Math.min(1, Math.max(0, t));
  const s = t * (kStops.length - 1);
  const i = Math.min(kStops.length - 2, Math.floor(s));
  const f = s - i;
  const a = kStops[i];
  const b = kStops[i + 1];
  return [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])];
}

// three.js takes vertex colours as linear RGB and writes sRGB to the screen, so sRGB colours are
// converted here to show the scale's hues unchanged.
export function srgbToLinear(c) {
  return c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4);
}

// Linear RGB (0..1) for each value, three floats each, for a BufferGeometry colour attribute.
// A 1024-entry table keeps a million vertices fast; its step (1/1023 of the scale) is below what a
// screen's 8 bits can show.
export function linearColors(values, scale) {
  const n = 1024;
  const table = new Float32Array(3 * n);
  for (let k = 0; k < n; ++k) {
    const c = vibgyor(scale.min + (k / (n - 1)) * (scale.max - scale.min), scale.min, scale.max);
    for (let j = 0; j < 3; ++j) table[3 * k + j] = srgbToLinear(c[j] / 255);
  }
  const grey = srgbToLinear(kGrey[0] / 255);
  const span = scale.max > scale.min ? scale.max - scale.min : 1;
  const out = new Float32Array(3 * values.length);
  for (let i = 0; i < values.length; ++i) {
    const v = values[i];
    if (Number.isNaN(v)) {
      out[3 * i] = out[3 * i + 1] = out[3 * i + 2] = grey;
      continue;
    }
    const t = scale.max > scale.min ? (v - scale.min) / span : v >= scale.max ? 1 : 0;
    const k = Math.round(Math.min(1, Math.max(0, t)) * (n - 1));
    out[3 * i] = table[3 * k];
    out[3 * i + 1] = table[3 * k + 1];
    out[3 * i + 2] = table[3 * k + 2];
  }
  return out;
}

export function cssColor(value, min, max) {
  const c = vibgyor(value, min, max);
  return `rgb(${Math.round(c[0])},${Math.round(c[1])},${Math.round(c[2])})`;
}

// The legend's colour bar: the seven stops at equal spacing, as the scale interpolates them.
export function cssGradient() {
  const parts = kStops.map((c, i) => `rgb(${c[0]},${c[1]},${c[2]}) ${((100 * i) / (kStops.length - 1)).toFixed(2)}%`);
  return `linear-gradient(to right, ${parts.join(", ")})`;
}
