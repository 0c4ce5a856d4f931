// The script of view.html (docs/viewer.md): reads the map the page carries and shows it with
// three.js. Bundled with three.js by build.mjs into one script with no network access.
import { loadData } from "./data.js";
import { Status, catchPageErrors } from "./status.js";
import { injectStyle } from "./style.js";
import { Viewer } from "./viewer.js";

// The threshold from `view.html?min_confidence=0.7`; 0 when absent.
function urlThreshold(status) {
  const raw = new URLSearchParams(window.location.search).get("min_confidence");
  if (raw === null || raw.trim() === "") return 0;
  const t = Number(raw);
  if (Number.isFinite(t)) return Math.min(1, Math.max(0, t));
  status.error(`min_confidence=${raw}: not a number; using 0`);
  return 0;
}

// The API for users' scripts; every call leaves the status current.
function exposeApi(viewer, status) {
  window.confmapViewer = {
    setMinConfidence: (t) => viewer.setMinConfidence(t),
    setLayer: (name, on) => viewer.setLayer(name, on),
    resetView: () => viewer.resetView(),
    status: () => status.snapshot(),
  };
}

function boot() {
  const status = new Status(document);
  catchPageErrors(window, status);
  status.write();
  try {
    injectStyle(document);
    const viewer = new Viewer(loadData(document, status), status);
    exposeApi(viewer, status);
    viewer.start(urlThreshold(status));
  } catch (e) {
    status.error(`viewer failed: ${e && e.message ? e.message : e}`);
  }
}

if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", boot);
else boot();
