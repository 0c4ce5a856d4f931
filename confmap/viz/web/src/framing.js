// The initial view (docs/viewer.md): among candidate directions, the camera that shows the whole map
// and fills the visible part of the canvas best. Plain arithmetic on sampled points, no three.js, so
// it costs the same for any map size (tens of milliseconds) and runs in node for tests.

const kMaxSamples = 20000;                        // points sampled from the map
const kAzimuthStepDeg = 30;                        // from x and from the points' long axis
const kAzimuthStep = (kAzimuthStepDeg * Math.PI) / 180;
const kElevationsDeg = [80, 65, 50, 35, 20];      // highest first: a tie keeps the higher
const kMargin = 0.04;                             // of the visible half-width and half-height
const kGridCols = 64;                             // the fill score's grid across the visible area
const kTieShare = 0.01;                           // a lower view must fill this much more to win
const kCentreSteps = 30;                          // bisection steps of the final centring
const kMinDepth = 0.02;                           // of the map's radius: the nearest point's depth
const kMinDistance = 0.5;                         // of the map's radius: the camera's from its target
const kMinRadius = 0.5;                           // metres: a map of one point is seen from this far
const kStrayCells = 32;                           // see trimStrays
const kStrayMin = 3;
const kStrayShare = 0.2;
const kSkipShare = 0.0005;                        // of the samples: those the fit may leave out
const kCoarseSamples = 4000;                      // what all candidates are first scored on
const kRefined = 8;                               // the best candidates scored again on all samples

// At most `max` of the points (Float32Arrays of x, y, z), evenly strided, as one Float32Array.
export function samplePoints(arrays, max = kMaxSamples) {
  const total = arrays.reduce((n, a) => n + Math.floor(a.length / 3), 0);
  const stride = Math.max(1, Math.ceil(total / max));
  const out = new Float32Array(3 * Math.ceil(total / stride));
  let n = 0;
  let skip = 0;  // points to pass over before the next sample, carried across the arrays
  for (const a of arrays) {
    const count = Math.floor(a.length / 3);
    let i = skip;
    for (; i < count && n < out.length; i += stride, ++n) {
      out[3 * n] = a[3 * i];
      out[3 * n + 1] = a[3 * i + 1];
      out[3 * n + 2] = a[3 * i + 2];
    }
    skip = i - count;
  }
  return out.subarray(0, 3 * n);
}

// The samples without stray ones (floating voxels far off the surface would otherwise shrink the
// whole map to a corner of the view): a sample stays where its cell of a grid of kStrayCells
// across the map's radius holds at least kStrayMin samples. Points too few or too sparse for
// that (more than kStrayShare would go) are kept as they are.
export function trimStrays(s) {
  if (s.length / 3 < 200) return s;
  const { lo, hi, radius } = boundsOf(s);
  const cell = radius / kStrayCells;
  const dims = [0, 1, 2].map((d) => Math.floor((hi[d] - lo[d]) / cell) + 1);
  const key = (i) => {
    const ix = Math.floor((s[i] - lo[0]) / cell), iy = Math.floor((s[i + 1] - lo[1]) / cell);
    return ix + dims[0] * (iy + dims[1] * Math.floor((s[i + 2] - lo[2]) / cell));
  };
  const counts = new Uint16Array(dims[0] * dims[1] * dims[2]);
  for (let i = 0; i < s.length; i += 3) counts[key(i)] = Math.min(65535, counts[key(i)] + 1);
  const out = new Float32Array(s.length);
  let k = 0;
  for (let i = 0; i < s.length; i += 3) {
    if (counts[key(i)] < kStrayMin) continue;
    out[k++] = s[i];
    out[k++] = s[i + 1];
    out[k++] = s[i + 2];
  }
  return k >= (1 - kStrayShare) * s.length ? out.subarray(0, k) : s;
}

// The points' bounding box, its middle (what the camera looks at) and its half-diagonal.
export function boundsOf(s) {
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < s.length; i += 3) {
    for (let d = 0; d < 3; ++d) {
      lo[d] = Math.min(lo[d], s[i + d]);
      hi[d] = Math.max(hi[d], s[i + d]);
    }
  }
  const centre = lo.map((v, d) => (v + hi[d]) / 2);
  return { lo, hi, centre, radius: Math.max(kMinRadius, 0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2])) };
}

// The azimuth (radians from x) of the points' principal horizontal axis, from their xy covariance.
export function principalAzimuth(s) {
  const n = s.length / 3;
  let mx = 0, my = 0;
  for (let i = 0; i < s.length; i += 3) [mx, my] = [mx + s[i] / n, my + s[i + 1] / n];
  let xx = 0, xy = 0, yy = 0;
  for (let i = 0; i < s.length; i += 3) {
    const dx = s[i] - mx, dy = s[i + 1] - my;
    [xx, xy, yy] = [xx + dx * dx, xy + dx * dy, yy + dy * dy];
  }
  return 0.5 * Math.atan2(2 * xy, xx - yy);
}

// The camera's frame for a view from azimuth az and elevation el (radians): dir points from the
// target to the camera, r to the screen's right, u up; world z is up.
export function viewBasis(az, el) {
  const dir = [Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el)];
  const r = [-Math.sin(az), Math.cos(az), 0];  // (-dir) x z, normalised
  const u = [-Math.sin(el) * Math.cos(az), -Math.sin(el) * Math.sin(az), Math.cos(el)];  // r x (-dir)
  return { dir, r, u };
}

// The points in the view's frame: their offsets from c along b.r, b.u and b.dir (towards the
// camera), into out (3 per point).
function project(s, c, b, out) {
  const [dx, dy, dz] = b.dir, [rx, ry] = b.r, [ux, uy, uz] = b.u;
  const [cx, cy, cz] = c;
  for (let i = 0; i < s.length; i += 3) {
    const x = s[i] - cx, y = s[i + 1] - cy, z = s[i + 2] - cz;
    out[i] = rx * x + ry * y;
    out[i + 1] = ux * x + uy * y + uz * z;
    out[i + 2] = dx * x + dy * y + dz * z;
  }
  return out;
}

// The (k+1)-th largest of the values pushed: the largest once the k largest are set aside.
class Largest {
  constructor(k) {
    this.v = new Float64Array(k + 1).fill(-Infinity);  // ascending
  }

  push(x) {
    const v = this.v;
    if (!(x > v[0])) return;
    let i = 0;
    for (; i + 1 < v.length && v[i + 1] < x; ++i) v[i] = v[i + 1];
    v[i] = x;
  }

  get value() {
    return this.v[0];
  }
}

// The nearest camera looking along -dir that sees the points p (from project) within tanH, tanV
// of its axis and at least kMinDepth * radius in front. Its eye is c + a r + b u + distance dir;
// a point (x, y, z) is in view when |x - a| <= (distance - z) tanH and |y - b| <= (distance - z)
// tanV, which is linear in a, b and distance, so the least distance and the centring a, b come in
// one pass, exactly. The few hardest points on each side (kSkipShare: strays that trimStrays
// left) are set aside.
function fitCamera(p, tanH, tanV, radius) {
  const minDepth = kMinDepth * radius;
  const k = Math.floor((kSkipShare * p.length) / 3);
  const e = [0, 1, 2, 3, 4].map(() => new Largest(k));
  for (let i = 0; i < p.length; i += 3) {
    const x = p[i], y = p[i + 1], z = p[i + 2];
    e[0].push(x + z * tanH);   // a >= this - distance tanH
    e[1].push(-x + z * tanH);  // a <= distance tanH - this
    e[2].push(y + z * tanV);
    e[3].push(-y + z * tanV);
    e[4].push(z);
  }
  const [px, qx, py, qy, zmax] = e.map((l) => l.value);
  const distance = Math.max((px + qx) / (2 * tanH), (py + qy) / (2 * tanV), zmax + minDepth, kMinDistance * radius);
  return { a: (px - qx) / 2, b: (py - qy) / 2, distance };
}

// The offset (a or b of fitCamera, axis 0 or 1) within lo..hi, where the camera still sees every
// point, that centres the points on the screen (as many pixels spare above as below, or left as
// right): bisection, as the screen's extent moves monotonically with it.
function centreOffset(p, f, axis, lo, hi) {
  const k = Math.floor((kSkipShare * p.length) / 3);
  const middle = (o) => {
    const top = new Largest(k), bottom = new Largest(k);
    for (let i = 0; i < p.length; i += 3) {
      const t = (p[i + axis] - o) / (f.distance - p[i + 2]);
      top.push(t);
      bottom.push(-t);
    }
    return top.value - bottom.value;  // twice the extent's middle; falls as o grows
  };
  for (let step = 0; step < kCentreSteps && hi - lo > 1e-6 * f.distance; ++step) {
    const o = (lo + hi) / 2;
    if (middle(o) > 0) lo = o;
    else hi = o;
  }
  return (lo + hi) / 2;
}

// The camera f moved across its line of sight to centre the points on the screen, as far as it
// can while seeing them all within tanH, tanV.
function centreOnScreen(p, f, tanH, tanV) {
  const k = Math.floor((kSkipShare * p.length) / 3);
  const e = [0, 1, 2, 3].map(() => new Largest(k));
  for (let i = 0; i < p.length; i += 3) {
    const depth = f.distance - p[i + 2];
    e[0].push(p[i] - depth * tanH);
    e[1].push(-p[i] - depth * tanH);
    e[2].push(p[i + 1] - depth * tanV);
    e[3].push(-p[i + 1] - depth * tanV);
  }
  const [xlo, xhi, ylo, yhi] = [e[0].value, -e[1].value, e[2].value, -e[3].value];
  const a = xlo < xhi ? centreOffset(p, f, 0, xlo, xhi) : f.a;
  const b = ylo < yhi ? centreOffset(p, f, 1, ylo, yhi) : f.b;
  return { ...f, a, b };
}

// The share of a cols x rows grid over the visible area (+-tanH by +-tanV) that the points p
// (from project) fall in, seen by the camera f (from fitCamera).
function fillScore(p, f, tanH, tanV, cols, rows) {
  const hit = new Uint8Array(cols * rows);
  let cells = 0;
  const sx = (0.5 * cols) / tanH, sy = (0.5 * rows) / tanV;
  for (let i = 0; i < p.length; i += 3) {
    const depth = f.distance - p[i + 2];
    if (!(depth > 0)) continue;
    const gx = Math.floor(((p[i] - f.a) * sx) / depth + 0.5 * cols);
    const gy = Math.floor(((p[i + 1] - f.b) * sy) / depth + 0.5 * rows);
    if (gx < 0 || gy < 0 || gx >= cols || gy >= rows || hit[gy * cols + gx]) continue;
    hit[gy * cols + gx] = 1;
    ++cells;
  }
  return cells / (cols * rows);
}

// Every candidate direction: each elevation, from azimuths every 30 degrees from x and from the
// points' long axis.
function candidates(s) {
  const axis = principalAzimuth(s);
  const out = [];
  for (const deg of kElevationsDeg) {
    for (let k = 0; k < 360 / kAzimuthStepDeg; ++k) {
      for (const az of [k * kAzimuthStep, axis + k * kAzimuthStep]) {
        out.push({ azimuth: az, elevation: deg, b: viewBasis(az, (deg * Math.PI) / 180) });
      }
    }
  }
  return out;
}

// The candidate's camera fitted to the points s (margin inside the visible area) and its score;
// target: where it looks, the point of its line of sight nearest the map's centre.
function evaluate(s, cand, map, tanH, tanV, work, centred = false) {
  const p = project(s, map.centre, cand.b, work.subarray(0, s.length));
  const [fitH, fitV] = [tanH * (1 - kMargin), tanV * (1 - kMargin)];
  const fit = fitCamera(p, fitH, fitV, map.radius);
  const f = centred ? centreOnScreen(p, fit, fitH, fitV) : fit;
  const rows = Math.max(8, Math.round((kGridCols * tanV) / tanH));
  const score = fillScore(p, f, tanH, tanV, kGridCols, rows);
  const target = map.centre.map((v, i) => v + f.a * cand.b.r[i] + f.b * cand.b.u[i]);
  return { cand, azimuth: cand.azimuth, elevation: cand.elevation, dir: cand.b.dir, target, distance: f.distance, score };
}

// The view that fills the visible area best with the map inside it. samples: from samplePoints;
// tanH, tanV: the visible area's half-width and half-height over the focal length. All candidates
// are scored on a few thousand of the samples, the best few again on all; of those the best wins,
// a higher one where a lower fills less than kTieShare more. Returns the target, the unit direction
// from it to the camera, the distance, the score, the angles (degrees for the elevation) and the
// map's radius; null without points.
export function chooseView(samples, tanH, tanV) {
  const s = trimStrays(samples);
  if (!s.length) return null;
  const map = boundsOf(s);
  const work = new Float32Array(s.length);
  const coarse = samplePoints([s], kCoarseSamples);
  const ranked = candidates(s).map((c) => ({ c, v: evaluate(coarse, c, map, tanH, tanV, work) }));
  ranked.sort((x, y) => y.v.score - x.v.score);
  const fine = ranked.slice(0, kRefined).map(({ c }) => evaluate(s, c, map, tanH, tanV, work));
  fine.sort((x, y) => y.elevation - x.elevation || y.score - x.score);
  let best = null;
  for (const v of fine) if (!best || v.score > best.score + kTieShare) best = v;
  return { ...evaluate(s, best.cand, map, tanH, tanV, work, true), radius: map.radius };
}


