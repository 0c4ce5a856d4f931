// Headless-browser test of a view.html (docs/viewer.md) against the run's surface_voxels.ply:
//   node test/view_test.mjs --page DIR/view.html --ply DIR/surface_voxels.ply [--screenshot OUT.png]
//                           [--min-drawn SHARE]   (of the canvas that must be drawn; default 0.15)
// Chromium (CHROMIUM, default /usr/bin/chromium) renders with SwiftShader and no network: every
// request other than file:, data: and blob: is aborted and fails the test. Prints one line per
// check; on the first failure prints one line with the reason and exits 1.
import { mkdtempSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve } from "node:path";
import { pathToFileURL } from "node:url";
import puppeteer from "puppeteer-core";
import { readPlyVertices } from "./ply.mjs";

const kWidth = 1280;
const kHeight = 800;
const kReadyTimeoutMs = 60000;
const kBackground = [244, 244, 244];  // #f4f4f4, the viewer's clear colour

class CheckFailed extends Error {}

function fail(reason) {
  throw new CheckFailed(reason);
}

function ok(message) {
  console.log(`ok   ${message}`);
}

function usage() {
  console.error("usage: node test/view_test.mjs --page DIR/view.html --ply DIR/surface_voxels.ply [--screenshot OUT.png] " +
                "[--min-drawn SHARE]");
  process.exit(2);
}

function parseArgs(argv) {
  const opts = {};
  for (let i = 0; i < argv.length; ++i) {
    const key = argv[i].replace(/^--/, "");
    if (!["page", "ply", "screenshot", "min-drawn"].includes(key) || i + 1 >= argv.length) usage();
    opts[key] = argv[++i];
  }
  if (!opts.page || !opts.ply) usage();
  opts.minDrawn = opts["min-drawn"] === undefined ? 0.15 : Number(opts["min-drawn"]);
  if (!(opts.minDrawn >= 0 && opts.minDrawn <= 1)) usage();
  return opts;
}

// The HTML outside its inline scripts loads nothing: no script src, no stylesheet link, no
// http(s) src or href (the bundle's own strings, e.g. the SVG namespace, are not loads).
function checkStaticHtml(html) {
  const outside = html.replace(/(<script\b[^>]*>)[\s\S]*?<\/script\s*>/gi, "$1</script>");
  if (/<script\b[^>]*\bsrc\s*=/i.test(outside)) fail("the page has a <script src=...>");
  if (/<link\b[^>]*\bhref\s*=/i.test(outside)) fail("the page has a <link href=...>");
  const url = /\b(?:src|href|srcset|data)\s*=\s*["']?\s*(https?:)?\/\//i.exec(outside);
  if (url) fail(`the page's HTML loads an external URL: ${url[0]}`);
  if (!/<pre id="confmap-status">/.test(outside)) fail('the page has no <pre id="confmap-status">');
}

async function launch(userDataDir) {
  return puppeteer.launch({
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    headless: true,
    pipe: true,  // DevTools over a pipe: the browser opens no port
    userDataDir,
    defaultViewport: { width: kWidth, height: kHeight, deviceScaleFactor: 1 },
    args: [
      "--no-sandbox", "--headless=new", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
      "--ignore-gpu-blocklist", "--disable-background-networking", "--disable-component-update",
      "--disable-sync", "--no-first-run", "--disable-quic", `--window-size=${kWidth},${kHeight}`,
    ],
  });
}

// A page whose every non-local request is aborted and logged, with console errors and page errors
// collected.
async function newPage(browser, log) {
  const page = await browser.newPage();
  await page.setRequestInterception(true);
  page.on("request", (r) => {
    if (/^(file|data|blob):/i.test(r.url())) return r.continue();
    log.requests.push(r.url());
    return r.abort("blockedbyclient");
  });
  page.on("console", (m) => m.type() === "error" && log.console.push(m.text()));
  page.on("pageerror", (e) => log.pageErrors.push(e && e.message ? e.message : String(e)));
  return page;
}

async function readStatus(page) {
  const text = await page.$eval("#confmap-status", (e) => e.textContent);
  try {
    return JSON.parse(text);
  } catch (e) {
    fail(`status is not JSON: ${text.slice(0, 200)}`);
  }
}

// Loads the page and waits for ready (or an error, which fails at once).
async function open(page, url) {
  await page.goto(url, { waitUntil: "load", timeout: kReadyTimeoutMs });
  try {
    await page.waitForFunction(
      () => {
        const s = JSON.parse(document.getElementById("confmap-status").textContent);
        return s.ready === true || s.errors.length > 0;
      },
      { timeout: kReadyTimeoutMs, polling: 100 },
    );
  } catch (e) {
    const s = await readStatus(page);
    fail(`status.ready not true within ${kReadyTimeoutMs / 1000} s (errors: ${JSON.stringify(s.errors)})`);
  }
  return readStatus(page);
}

function checkClean(log, status, when) {
  if (log.requests.length) fail(`${when}: external request ${log.requests[0]} (${log.requests.length} in all)`);
  if (status.errors.length) fail(`${when}: status.errors: ${JSON.stringify(status.errors)}`);
  if (log.pageErrors.length) fail(`${when}: page error: ${log.pageErrors[0]}`);
  if (log.console.length) fail(`${when}: console error: ${log.console[0]}`);
}

async function checkReady(page, url, log) {
  const status = await open(page, url);
  if (status.ready !== true) fail(`status.ready is not true (errors: ${JSON.stringify(status.errors)})`);
  checkClean(log, status, "after loading");
  ok("1. ready within 60 s; no status errors, console errors, page errors or external requests");
  if (!(status.triangles_shown > 1000)) fail(`triangles_shown ${status.triangles_shown}, not > 1000`);
  ok(`2. triangles_shown ${status.triangles_shown} > 1000 (voxels_shown ${status.voxels_shown})`);
  return status;
}

// In the page: the canvas's pixels through a 2D copy (the WebGL canvas keeps its drawing buffer).
// Returns the share that differs from the background and the pixel share of each 30-degree hue
// bin among saturated (s > 0.35), not dark (v > 0.25) pixels.
function canvasStatsInPage(bg) {
  const gl = document.querySelector("canvas");
  const c = document.createElement("canvas");
  c.width = gl.width;
  c.height = gl.height;
  const ctx = c.getContext("2d");
  ctx.drawImage(gl, 0, 0);
  const px = ctx.getImageData(0, 0, c.width, c.height).data;
  const bins = new Array(12).fill(0);
  let drawn = 0;
  for (let i = 0; i < px.length; i += 4) {
    const r = px[i], g = px[i + 1], b = px[i + 2];
    if (Math.max(Math.abs(r - bg[0]), Math.abs(g - bg[1]), Math.abs(b - bg[2])) > 10) ++drawn;
    const max = Math.max(r, g, b), min = Math.min(r, g, b);
    const v = max / 255, s = max ? (max - min) / max : 0;
    if (s <= 0.35 || v <= 0.25) continue;
    const d = max - min;
    let h = max === r ? (g - b) / d : max === g ? 2 + (b - r) / d : 4 + (r - g) / d;
    h = (h * 60 + 360) % 360;
    ++bins[Math.min(11, Math.floor(h / 30))];
  }
  const n = px.length / 4;
  return { width: c.width, height: c.height, drawnShare: drawn / n, binShares: bins.map((k) => k / n) };
}

async function checkPixels(page, screenshot, minDrawn) {
  const st = await page.evaluate(canvasStatsInPage, kBackground);
  if (screenshot) await page.screenshot({ path: screenshot });
  const hues = st.binShares.map((s, i) => [i * 30, s]).filter(([, s]) => s >= 0.002);
  const drawn = (100 * st.drawnShare).toFixed(1);
  if (st.drawnShare < minDrawn) fail(`only ${drawn}% of the ${st.width}x${st.height} canvas differs from the background`);
  if (hues.length < 3) fail(`only ${hues.length} hue bins of 30 degrees hold >= 0.2% of the pixels`);
  const list = hues.map(([h, s]) => `${h}:${(100 * s).toFixed(1)}%`).join(" ");
  ok(`3. ${drawn}% of the canvas drawn; ${hues.length} hues (${list})${screenshot ? `; screenshot ${screenshot}` : ""}`);
  return st;
}

const nextFrames = (page) => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

// A drag turns the view; the panel's "reset view" brings back the opening one, pixel for pixel
// (as far as the drawn share and hues tell).
async function checkResetView(page, first) {
  const from = { x: 800, y: 400 };
  await page.mouse.move(from.x, from.y);
  await page.mouse.down();
  await page.mouse.move(from.x + 160, from.y + 60, { steps: 8 });
  await page.mouse.up();
  await nextFrames(page);
  const turned = await page.evaluate(canvasStatsInPage, kBackground);
  const differs = (a, b) => Math.abs(a.drawnShare - b.drawnShare) > 1e-3 || a.binShares.some((v, i) => Math.abs(v - b.binShares[i]) > 1e-3);
  if (!differs(turned, first)) fail("a drag on the canvas did not change the view");
  const button = await page.$("#confmap-reset-view");
  if (!button) fail("no reset view button (#confmap-reset-view)");
  await button.click();
  await nextFrames(page);
  const back = await page.evaluate(canvasStatsInPage, kBackground);
  if (differs(back, first))
    fail(`after reset view ${(100 * back.drawnShare).toFixed(2)}% drawn, at opening ${(100 * first.drawnShare).toFixed(2)}%`);
  ok(`3b. a drag turns the view (${(100 * turned.drawnShare).toFixed(1)}% drawn); reset view restores it (${(100 * back.drawnShare).toFixed(1)}%)`);
}

async function setSlider(page, value) {
  const found = await page.evaluate((v) => {
    const s = document.querySelector("input[type=range]");
    if (!s) return false;
    s.value = String(v);
    s.dispatchEvent(new Event("input", { bubbles: true }));
    return true;
  }, value);
  if (!found) fail("no slider (input[type=range]) on the page");
}

async function checkThreshold(page, url, before, log) {
  await setSlider(page, 0.9);
  const s1 = await readStatus(page);
  if (!(s1.triangles_shown < before.triangles_shown && s1.triangles_shown > 0))
    fail(`slider at 0.9: triangles_shown ${s1.triangles_shown}, expected 0 < n < ${before.triangles_shown}`);
  if (Math.abs(s1.min_confidence - 0.9) > 1e-9) fail(`slider at 0.9: status.min_confidence ${s1.min_confidence}`);
  const s2 = await open(page, `${url}?min_confidence=0.9`);
  checkClean(log, s2, "?min_confidence=0.9");
  if (!(s2.ready && s2.triangles_shown > 0 && s2.triangles_shown < before.triangles_shown))
    fail(`?min_confidence=0.9: triangles_shown ${s2.triangles_shown}, expected 0 < n < ${before.triangles_shown}`);
  if (s2.triangles_shown !== s1.triangles_shown)
    fail(`?min_confidence=0.9 shows ${s2.triangles_shown} triangles, the slider at 0.9 ${s1.triangles_shown}`);
  const slider = await page.$eval("input[type=range]", (e) => e.value);
  if (Math.abs(parseFloat(slider) - 0.9) > 1e-9) fail(`?min_confidence=0.9: the slider shows ${slider}`);
  ok(`4. threshold 0.9 by slider and by URL: ${s2.triangles_shown} of ${before.triangles_shown} triangles, slider ${slider}`);
}

// In the page: up to `max` client pixels, nearest the canvas's centre first and `apart` pixels
// from each other, where the canvas is the top element (not under the panel) and the pixel and its
// neighbours 6 px away are all drawn (or all background), so a click there surely hits (or
// misses) the map. Its first lines repeat canvasStatsInPage's: page.evaluate sends each function
// alone into the page, where the other is not defined.
function findPixelsInPage(bg, wantDrawn, max, apart) {
  const gl = document.querySelector("canvas");
  const c = document.createElement("canvas");
  c.width = gl.width;
  c.height = gl.height;
  const ctx = c.getContext("2d");
  ctx.drawImage(gl, 0, 0);
  const px = ctx.getImageData(0, 0, c.width, c.height).data;
  const drawn = (x, y) => {
    const i = 4 * (y * c.width + x);
    return Math.max(Math.abs(px[i] - bg[0]), Math.abs(px[i + 1] - bg[1]), Math.abs(px[i + 2] - bg[2])) > 10;
  };
  const r = 6;
  const cands = [];
  for (let y = r; y < c.height - r; y += 3) {
    for (let x = r; x < c.width - r; x += 3) {
      const all = [[0, 0], [r, 0], [-r, 0], [0, r], [0, -r]].every(([dx, dy]) => drawn(x + dx, y + dy) === wantDrawn);
      if (all) cands.push([x, y, (x - c.width / 2) ** 2 + (y - c.height / 2) ** 2]);
    }
  }
  cands.sort((a, b) => a[2] - b[2]);
  const rect = gl.getBoundingClientRect();
  const scale = rect.width / c.width;
  const out = [];
  for (const [x, y] of cands) {
    const cx = rect.left + (x + 0.5) * scale;
    const cy = rect.top + (y + 0.5) * scale;
    if (out.some((p) => Math.hypot(p.x - cx, p.y - cy) < apart)) continue;
    if (document.elementFromPoint(cx, cy) === gl) out.push({ x: cx, y: cy });
    if (out.length >= max) break;
  }
  return out;
}

// Unchecks a layer's check box (the viewer's #confmap-layer-NAME), or calls the script API where the
// page has no such box; an absent (disabled) layer is left as it is.
async function hideLayer(page, name) {
  const box = await page.$(`#confmap-layer-${name}`);
  if (!box) return page.evaluate((n) => window.confmapViewer.setLayer(n, false), name);
  const [checked, disabled] = await box.evaluate((e) => [e.checked, e.disabled]);
  if (checked && !disabled) await box.click();
}

async function clickAndRead(page, at, wantPicked) {
  await page.mouse.click(at.x, at.y);
  await page
    .waitForFunction((w) => (JSON.parse(document.getElementById("confmap-status").textContent).picked !== null) === w,
      { timeout: 5000, polling: 50 }, wantPicked)
    .catch(() => {});
  return readStatus(page);
}

const relClose = (a, b) => Math.abs(a - b) <= 1e-4 * Math.max(Math.abs(a), Math.abs(b)) + 1e-12;

// The PLY vertex at the picked position (within 1e-4 m), or -1: the page carries every observed
// surface voxel, surface_voxels.ply only those the mesh thresholds keep.
function plyRow(ply, picked) {
  const [px, py, pz] = picked.position;
  let best = -1;
  let bestD = Infinity;
  for (let i = 0; i < ply.count; ++i) {
    const d = Math.max(Math.abs(ply.x[i] - px), Math.abs(ply.y[i] - py), Math.abs(ply.z[i] - pz));
    if (d < bestD) [best, bestD] = [i, d];
  }
  return bestD <= 1e-4 ? best : -1;
}

// The PLY's voxel must carry the picked values.
function checkAgainstPly(ply, picked, row) {
  for (const key of ["confidence", "weight", "observations", "distance"]) {
    if (!ply[key]) fail(`the PLY has no property ${key}`);
    const want = ply[key][row];
    if (typeof picked[key] !== "number" || !relClose(picked[key], want)) fail(`picked ${key} ${picked[key]}, the PLY's voxel ${want}`);
  }
  if (ply.distance_std) {
    const want = ply.distance_std[row];
    const same = Number.isNaN(want) ? picked.distance_std === null : picked.distance_std !== null && relClose(picked.distance_std, want);
    if (!same) fail(`picked distance_std ${picked.distance_std}, the PLY's voxel ${want}`);
  }
}

// A click on the mesh picks a voxel and reads the mesh's confidence there, a number on 0..1.
function checkMeshPick(picked, at, when) {
  if (!picked) fail(`${when}: a click on the mesh at (${at.x}, ${at.y}) left status.picked null`);
  const c = picked.mesh_confidence;
  if (typeof c !== "number" || !(c >= 0 && c <= 1)) fail(`${when}: picked.mesh_confidence ${c}, expected a number on 0..1`);
}

// Clicks mesh pixels, nearest the centre first, until one picks a voxel that surface_voxels.ply
// holds (and checks every pick on the way); returns that pick and the PLY row.
async function pickPlyVoxel(page, ply) {
  const spots = await page.evaluate(findPixelsInPage, kBackground, true, 40, 25);
  if (!spots.length) fail("no canvas pixel drawn with the mesh outside the panel");
  for (const at of spots) {
    const s = await clickAndRead(page, at, true);
    checkMeshPick(s.picked, at, "threshold 0");
    const row = plyRow(ply, s.picked);
    if (row >= 0) return { at, picked: s.picked, row };
  }
  fail(`none of ${spots.length} clicks on the mesh picked a voxel that ${ply.count}-vertex surface_voxels.ply holds`);
}

// At 0.9 the voxel layer may be empty (voxel confidences are lower than the mesh's); a click on
// the mesh still picks the nearest of all voxels.
async function checkPickAtHighThreshold(page) {
  await setSlider(page, 0.9);
  await nextFrames(page);  // redrawn
  const spots = await page.evaluate(findPixelsInPage, kBackground, true, 10, 25);
  if (!spots.length) fail("slider at 0.9: no canvas pixel drawn with the mesh outside the panel");
  let s = null;
  let at = null;
  for (at of spots) if ((s = await clickAndRead(page, at, true)).picked) break;  // a sliver's edge may miss
  checkMeshPick(s.picked, at, "slider at 0.9");
  const p = s.picked;
  const below = p.confidence !== null && p.confidence < 0.9 ? ", below the threshold" : "";
  ok(`7. at 0.9 a click on the mesh picks voxel ${p.index} (voxel confidence ${p.confidence.toFixed(3)}${below}; ` +
    `mesh confidence there ${p.mesh_confidence.toFixed(3)})`);
}

async function checkPick(page, url, ply, log) {
  const s0 = await open(page, url);
  checkClean(log, s0, "reopened");
  for (const name of ["voxels", "trajectory", "esdf"]) await hideLayer(page, name);
  const s1 = await readStatus(page);
  if (s1.voxels_shown !== 0 || s1.layers.voxels || s1.layers.trajectory || s1.layers.esdf)
    fail(`layers hidden, yet voxels_shown ${s1.voxels_shown}, layers ${JSON.stringify(s1.layers)}`);
  if (s1.triangles_shown !== s0.triangles_shown) fail(`hiding the other layers changed triangles_shown`);
  const { at, picked: p, row } = await pickPlyVoxel(page, ply);
  checkAgainstPly(ply, p, row);
  ok(`5. click at (${at.x.toFixed(0)}, ${at.y.toFixed(0)}) picked voxel ${p.index} at ${p.position.map((v) => v.toFixed(4)).join(",")}: ` +
    `PLY vertex ${row} has its confidence ${p.confidence.toFixed(4)}, weight ${p.weight.toFixed(3)}, observations ${p.observations}; ` +
    `mesh confidence there ${p.mesh_confidence.toFixed(3)}`);
  const [bg] = await page.evaluate(findPixelsInPage, kBackground, false, 1, 0);
  if (!bg) fail("no background pixel outside the panel");
  const s3 = await clickAndRead(page, bg, false);
  if (s3.picked !== null) fail(`a click on the background at (${bg.x}, ${bg.y}) left picked ${JSON.stringify(s3.picked)}`);
  ok("6. a click on the background clears the pick");
  await checkPickAtHighThreshold(page);
  checkClean(log, await readStatus(page), "after picking");
  ok("8. no errors, console errors or requests all along");
}

function readInputs(opts) {
  let html;
  try {
    html = readFileSync(opts.page, "utf8");
  } catch (e) {
    fail(`${opts.page}: cannot read: ${e.message}`);
  }
  checkStaticHtml(html);
  ok(`0. ${opts.page}: ${(html.length / 1048576).toFixed(1)} MiB; no script src, link href or http(s) load in its HTML`);
  try {
    return readPlyVertices(opts.ply);
  } catch (e) {
    fail(e.message);
  }
}

async function main() {
  const opts = parseArgs(process.argv.slice(2));
  const url = pathToFileURL(resolve(opts.page)).href;
  const dir = mkdtempSync(join(tmpdir(), "confmap-view-test-"));
  const log = { requests: [], console: [], pageErrors: [] };
  let browser = null;
  let code = 0;
  try {
    const ply = readInputs(opts);
    browser = await launch(dir);
    const page = await newPage(browser, log);
    const before = await checkReady(page, url, log);
    await checkResetView(page, await checkPixels(page, opts.screenshot, opts.minDrawn));
    await checkThreshold(page, url, before, log);
    await checkPick(page, url, ply, log);
    console.log("PASS");
  } catch (e) {
    console.log(`FAIL: ${e instanceof CheckFailed ? e.message : String(e && e.stack ? e.stack.split("\n")[0] : e)}`);
    code = 1;
  } finally {
    if (browser) await browser.close().catch(() => {});
    rmSync(dir, { recursive: true, force: true });
  }
  process.exit(code);
}

main();
