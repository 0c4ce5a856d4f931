// The WebGL canvas over the whole window: renderer, camera (world z up), lights, orbit controls,
// and rendering on demand rather than every frame (a still map costs no power).
import {
  Box3,
  Color,
  DirectionalLight,
  HemisphereLight,
  PerspectiveCamera,
  Scene,
  Vector3,
  WebGLRenderer,
} from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { chooseView } from "./framing.js";

export const kBackground = 0xf4f4f4;
const kFovDeg = 45;

// The renderer, or null (with an error) where the browser has no WebGL.
export function createRenderer(status) {
  try {
    const renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    renderer.debug.onShaderError = (gl, program) => {
      status.error(`WebGL shader error: ${gl.getProgramInfoLog(program) || "program did not link"}`);
    };
    return renderer;
  } catch (e) {
    status.error(`WebGL unavailable: ${e && e.message ? e.message : e}`);
    return null;
  }
}

export function createScene() {
  const scene = new Scene();
  scene.background = new Color(kBackground);
  const sky = new HemisphereLight(0xffffff, 0x6a6a6a, 1.6);
  sky.position.set(0, 0, 1);  // the hemisphere's "up" follows world z
  scene.add(sky);
  const sun = new DirectionalLight(0xffffff, 1.4);
  sun.position.set(0.4, -0.6, 1);
  scene.add(sun);
  return scene;
}

export class View {
  constructor(renderer, scene, status) {
    this.renderer = renderer;
    this.scene = scene;
    this.status = status;
    this.camera = new PerspectiveCamera(kFovDeg, 1, 0.01, 1000);
    this.camera.up.set(0, 0, 1);
    this.canvas = renderer.domElement;
    this.canvas.id = "confmap-canvas";
    document.body.appendChild(this.canvas);
    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.addEventListener("change", () => this.requestRender());
    this.coveredLeft = 0;  // pixels of the canvas's left the panel hides
    this.pending = false;
    this.canvas.addEventListener("webglcontextlost", (e) => {
      e.preventDefault();
      status.error("WebGL context lost");
    });
    window.addEventListener("resize", () => this.resize());
    this.resize();
  }

  // The projection's centre moves to the middle of the part the panel leaves free, so the framed
  // map is not half under the panel, while the canvas still fills the window.
  resize() {
    const w = Math.max(1, window.innerWidth);
    const h = Math.max(1, window.innerHeight);
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    const covered = Math.min(this.coveredLeft, 0.6 * w);
    if (covered > 0) this.camera.setViewOffset(w, h, -covered / 2, 0, w, h);
    else this.camera.clearViewOffset();
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  setCoveredLeft(px) {
    this.coveredLeft = px;
    this.resize();
  }

  // Places the camera where chooseView (framing.js) finds it fills the free part of the window
  // best with the whole map in view: samples (Float32Array of x, y, z) from the map's points, or
  // the box's corners where there are none. Kept as the home view that resetView returns to.
  frame(samples, box) {
    const b = box.isEmpty() ? new Box3(new Vector3(-1, -1, -1), new Vector3(1, 1, 1)) : box;
    this.frameSamples = samples.length ? samples : boxCorners(b);
    this.resetView();
  }

  // Back to the chosen view, chosen again for the window and panel as they are now.
  resetView() {
    if (!this.frameSamples) return;
    const w = Math.max(1, window.innerWidth);
    const h = Math.max(1, window.innerHeight);
    const tanV = Math.tan((kFovDeg * Math.PI) / 360);
    const freeWidth = Math.max(0.2 * h, w - Math.min(this.coveredLeft, 0.6 * w));
    const view = chooseView(this.frameSamples, (tanV * freeWidth) / h, tanV);
    if (!view) return;
    this.camera.position.fromArray(view.target).addScaledVector(new Vector3().fromArray(view.dir), view.distance);
    this.camera.near = view.distance / 500;
    this.camera.far = view.distance + 8 * view.radius;
    this.camera.updateProjectionMatrix();
    this.controls.target.fromArray(view.target);
    this.controls.update();
    this.homeView = view;
    this.requestRender();
  }

  requestRender() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.renderNow();
    });
  }

  // True when the frame was drawn; a failure is an error, not an exception out of an event.
  renderNow() {
    try {
      this.renderer.render(this.scene, this.camera);
      return !this.renderer.getContext().isContextLost();
    } catch (e) {
      this.status.error(`render failed: ${e && e.message ? e.message : e}`);
      return false;
    }
  }
}

function boxCorners(b) {
  const out = new Float32Array(24);
  for (let i = 0; i < 8; ++i) {
    out.set([i & 1 ? b.max.x : b.min.x, i & 2 ? b.max.y : b.min.y, i & 4 ? b.max.z : b.min.z], 3 * i);
  }
  return out;
}
