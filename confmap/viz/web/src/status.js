// The page's state for scripts and tests: `<pre id="confmap-status">` holds it as JSON, rewritten
// after every change (docs/viewer.md, "For scripts and tests").

const kMaxErrors = 100;  // a broken page could report one error per frame; keep the first ones

export class Status {
  constructor(doc) {
    this.element = doc.getElementById("confmap-status");
    if (!this.element) {
      // A page without the element still gets one, so scripts find the state where they look.
      this.element = doc.createElement("pre");
      this.element.id = "confmap-status";
      doc.body.appendChild(this.element);
    }
    this.state = {
      ready: false,
      errors: [],
      triangles_shown: 0,
      voxels_shown: 0,
      min_confidence: 0,
      picked: null,
      layers: { mesh: false, voxels: false, trajectory: false, esdf: false },
    };
    this.listeners = [];
  }

  // Records one message as one line; listeners (the panel) show it.
  error(message) {
    const line = String(message).replace(/\s+/g, " ").trim() || "unknown error";
    if (this.state.errors.length < kMaxErrors) this.state.errors.push(line);
    this.write();
    for (const f of this.listeners) f(this.state.errors);
  }

  set(changes) {
    Object.assign(this.state, changes);
    this.write();
  }

  write() {
    this.element.textContent = JSON.stringify(this.state);
  }

  // A deep copy, so a user's script cannot change the page's state by editing it.
  snapshot() {
    return JSON.parse(JSON.stringify(this.state));
  }
}

// Script errors anywhere on the page, and rejected promises nobody handled, become status errors.
export function catchPageErrors(win, status) {
  win.addEventListener("error", (e) => {
    const where = e.filename ? ` (${e.filename.split("/").pop()}:${e.lineno})` : "";
    status.error(`script error: ${e.message || e.error || "unknown"}${where}`);
  });
  win.addEventListener("unhandledrejection", (e) => {
    const r = e.reason;
    status.error(`unhandled rejection: ${r && r.message ? r.message : String(r)}`);
  });
}
