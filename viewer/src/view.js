// mount(el, host): the three.js view of a BSV1 scene in an element, with its
// overlay. Renders on demand only (controls, state changes, resizes).
import {
  AmbientLight, BufferAttribute, BufferGeometry, Color, DirectionalLight, PerspectiveCamera, Points, Raycaster, Scene, Vector2, Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { decode } from './format.js';
import { Content } from './content.js';
import { placeCamera, fitFov, viewDirection } from './camera.js';
import { formatNumber } from './colormap.js';
import { DIRS } from './cap.js';
import { Overlay } from './ui.js';
import { pointsMaterial } from './materials.js';

const CLICK_SLOP = 4; // CSS pixels a click may move and stay a click
const KEY_OFFSET = new Vector3(-0.4, 0.3, 0.9);

function dirIndex(dir) {
  const d = typeof dir === 'number' ? dir : DIRS.indexOf(String(dir));
  if (!(d >= 0 && d < 3)) throw new Error(`unknown cut direction ${JSON.stringify(dir)} (expected u, v or w)`);
  return d;
}

/** Frames further apart than this while interacting switch to half resolution. */
const SLOW_FRAME_MS = 40;

export class View {
  #pending = 0; // the scheduled animation frame
  #updates = 0; // the latest update() call: an earlier one that ends later is dropped

  constructor(el, host = {}) {
    this.el = el;
    this.host = host;
    this.frames = 0;
    this.content = null;
    this.fit = null;
    this.disposed = false;

    if (el.ownerDocument.defaultView.getComputedStyle(el).position === 'static') el.style.position = 'relative';
    el.style.overflow = 'hidden';
    this.autoHeight = el.clientHeight === 0;
    this.insetRight = 0; // CSS pixels at the right kept for a side panel (the editor's)

    this.renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true, alpha: false });
    this.basePixelRatio = Math.min(el.ownerDocument.defaultView.devicePixelRatio || 1, 2);
    this.renderer.setPixelRatio(this.basePixelRatio);
    // Adaptive resolution: while the user turns the camera or drags a point,
    // frames that come slower than SLOW_FRAME_MS apart (a software renderer, a
    // weak GPU) are drawn at half the pixel ratio; full resolution returns when
    // the interaction ends.
    this.interacting = false;
    this.lowRes = false;
    this.lastFrameAt = 0;
    const canvas = this.renderer.domElement;
    canvas.style.cssText = 'display: block; position: absolute; inset: 0; width: 100%; height: 100%; outline: none; touch-action: none;';
    canvas.dataset.testid = 'canvas';
    el.appendChild(canvas);
    // the axes' labels: text over the canvas, placed at each frame
    this.labelLayer = el.ownerDocument.createElement('div');
    this.labelLayer.dataset.testid = 'axis-labels';
    this.labelLayer.style.cssText = 'position: absolute; inset: 0; pointer-events: none; overflow: hidden; font: 11px system-ui, sans-serif; color: #404040;';
    el.appendChild(this.labelLayer);
    this.labels = [];

    this.scene = new Scene();
    this.scene.background = new Color(0xffffff);
    this.camera = new PerspectiveCamera(30, 1, 0.01, 1000);
    this.camera.up.set(0, 0, 1);
    this.scene.add(this.camera);
    // Lights as in the still pictures (plot.Scene._shade): an ambient term, a
    // headlight, and a key light from the upper left of the view direction
    // (placed in render()). Intensities in three.js's units (pi = full).
    this.scene.add(new AmbientLight(0xffffff, 0.75));
    this.headlight = new DirectionalLight(0xffffff, 1.25);
    this.headlight.position.set(0, 0, 0);
    this.headlight.target.position.set(0, 0, -1);
    this.camera.add(this.headlight, this.headlight.target);
    this.keylight = new DirectionalLight(0xffffff, 1.1);
    this.scene.add(this.keylight, this.keylight.target);

    this.resolution = new Vector2(1, 1);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.addEventListener('change', () => this.requestRender());
    this.controls.addEventListener('start', () => this.setInteracting(true));
    this.controls.addEventListener('end', () => this.setInteracting(false));

    this.overlay = new Overlay(el, {
      onView: (name) => this.setView(name),
      onVisible: (i, v) => this.setVisible(i, v),
      onOpacity: (i, a) => this.setOpacity(i, a),
      onCut: (i, d, c) => this.setCut(i, d, c),
    });

    this.raycaster = new Raycaster();
    // The picked vertex: a dot drawn over everything.
    const markerGeometry = new BufferGeometry();
    markerGeometry.setAttribute('position', new BufferAttribute(new Float32Array(3), 3));
    this.marker = new Points(markerGeometry, pointsMaterial({ color: [0.85, 0.1, 0.1], size: 9, pixelRatio: this.renderer.getPixelRatio(), opacity: 1 }));
    Object.assign(this.marker.material, { depthTest: false, depthWrite: false, transparent: true }); // drawn last, over everything
    this.marker.renderOrder = 10;
    this.marker.frustumCulled = false;
    this.marker.visible = false;
    this.scene.add(this.marker);
    this.down = null;
    this.clickHandler = null; // (pointerup event) => true when it used the click (edit mode)
    this.onPointerDown = (e) => { this.down = e.button === 0 ? { x: e.clientX, y: e.clientY } : null; };
    this.onPointerUp = (e) => {
      const d = this.down;
      this.down = null;
      if (!d || e.button !== 0 || Math.hypot(e.clientX - d.x, e.clientY - d.y) > CLICK_SLOP) return;
      // An editor's click (a control point, or the end of a gizmo drag) is not a pick of the surface.
      if (this.clickHandler && this.clickHandler(e)) return;
      this.pick(e.clientX, e.clientY);
    };
    canvas.addEventListener('pointerdown', this.onPointerDown);
    canvas.addEventListener('pointerup', this.onPointerUp);

    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(el);
    this.resize();
  }

  /** Keeps px CSS pixels at the element's right for a side panel: the canvas takes the rest. */
  setInsetRight(px) {
    this.insetRight = Math.max(0, px);
    this.renderer.domElement.style.width = px > 0 ? `calc(100% - ${px}px)` : '100%';
    this.overlay.root.style.setProperty('--bsv-inset-right', `${this.insetRight}px`);
    this.resize();
  }

  /** Schedules one frame (coalesced). */
  requestRender() {
    if (this.#pending || this.disposed) return;
    this.#pending = requestAnimationFrame(() => {
      this.#pending = 0;
      this.render();
    });
  }

  /** The user turns the camera or drags (true) or stopped (false): see the adaptive resolution above. */
  setInteracting(on) {
    this.interacting = on;
    this.lastFrameAt = 0;
    if (!on && this.lowRes) {
      this.lowRes = false;
      this.renderer.setPixelRatio(this.basePixelRatio);
      this.resize();
      this.requestRender();
    }
  }

  /** Draws a frame now. */
  render() {
    if (this.disposed || !this.content) return;
    const now = performance.now();
    if (this.interacting && !this.lowRes && this.lastFrameAt && now - this.lastFrameAt > SLOW_FRAME_MS) {
      this.lowRes = true;
      this.renderer.setPixelRatio(this.basePixelRatio / 2);
      this.resize();
    }
    this.lastFrameAt = now;
    // The key light: from the view direction plus (-0.4, 0.3, 0.9) (world), as in the stills.
    const target = this.controls.target;
    const toEye = this.camera.position.clone().sub(target).normalize();
    this.keylight.target.position.copy(target);
    this.keylight.position.copy(target).add(toEye.add(KEY_OFFSET).normalize());
    this.renderer.render(this.scene, this.camera);
    this.#placeLabels();
    this.frames += 1;
    if (this.frames === 1) this.el.dataset.bsolidReady = '1';
  }

  /** One element per axis label of the content (Scene(axes=True)). */
  #buildLabels(content) {
    this.labelLayer.replaceChildren();
    this.labels = content.axisLabels.map((label) => {
      const div = this.el.ownerDocument.createElement('div');
      div.textContent = label.kind === 'name' ? ` ${label.text}` : label.text;
      div.style.cssText = label.kind === 'name'
        ? 'position: absolute; left: 0; top: 0; font-size: 13px; color: #1a1a1a; white-space: pre;'
        : 'position: absolute; left: 0; top: 0; white-space: pre;';
      div.dataset.kind = label.kind;
      this.labelLayer.appendChild(div);
      return { div, position: new Vector3(...label.position), kind: label.kind };
    });
  }

  /** Each label at its point's place on the canvas: ticks right-aligned below it (as the stills), names after it. */
  #placeLabels() {
    if (!this.labels.length) return;
    const w = this.el.clientWidth - this.insetRight;
    const h = this.resolution.y;
    const p = new Vector3();
    for (const { div, position, kind } of this.labels) {
      p.copy(position).project(this.camera);
      const x = ((p.x + 1) / 2) * w;
      const y = ((1 - p.y) / 2) * h;
      const shift = kind === 'name' ? 'translate(0, -50%)' : 'translate(-100%, 0)';
      div.style.transform = `translate(${x.toFixed(1)}px, ${y.toFixed(1)}px) ${shift}`;
      div.style.visibility = p.z < 1 ? 'visible' : 'hidden';
    }
  }

  resize() {
    if (this.disposed) return;
    let w = this.el.clientWidth - this.insetRight;
    let h = this.el.clientHeight;
    if (this.autoHeight) {
      // An element without a height of its own (a notebook cell): the scene's image height.
      const size = this.content?.scene.image_size;
      h = Array.isArray(size) && size[1] > 0 ? size[1] : 480;
      this.el.style.height = `${h}px`;
    }
    w = Math.max(w, 1);
    h = Math.max(h, 1);
    this.renderer.setSize(w, h, false);
    this.resolution.set(w, h);
    this.camera.aspect = w / h;
    if (this.fit) this.camera.fov = fitFov(this.fit, this.camera.aspect);
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  /** Replaces the geometry with a new blob (keeps the camera, once it is placed). */
  async update(data) {
    const ticket = ++this.#updates;
    let content;
    try {
      const decoded = await decode(await data);
      if (this.disposed || ticket !== this.#updates) return;
      content = new Content(decoded, { resolution: this.resolution, pixelRatio: this.renderer.getPixelRatio() });
    } catch (e) {
      if (this.disposed || ticket !== this.#updates) return;
      this.fail(e);
      throw e;
    }
    const first = !this.content;
    if (this.content) {
      carryState(this.content, content);
      this.scene.remove(this.content.group);
      this.content.dispose();
    }
    this.content = content;
    this.scene.add(content.group);
    this.overlay.clearError();
    delete this.el.dataset.bsolidError;
    this.overlay.build(content);
    this.#buildLabels(content);
    this.#showPick(null);
    this.#showColorbars();
    if (first) {
      this.resize();
      this.setView('viewpoint');
    }
    this.requestRender();
  }

  fail(e) {
    const message = e && e.message ? e.message : String(e);
    this.overlay.showError(message);
    this.el.dataset.bsolidError = message;
    console.error('bsolid viewer:', e);
  }

  #content() {
    if (!this.content) throw new Error('no scene loaded');
    return this.content;
  }

  /** 'viewpoint' (the scene's view_point) or '+x', '-x', '+y', '-y', '+z', '-z'. */
  setView(name) {
    const { scene } = this.#content();
    const cam = placeCamera(viewDirection(name, scene.view_point), scene.bounds);
    this.fit = cam;
    this.camera.position.fromArray(cam.position);
    this.camera.near = cam.near;
    this.camera.far = cam.far;
    this.camera.fov = fitFov(cam, this.camera.aspect);
    this.camera.updateProjectionMatrix();
    this.controls.target.fromArray(cam.target);
    this.camera.lookAt(this.controls.target);
    this.controls.update();
    this.requestRender();
  }

  setCut(itemIndex, dir, value) {
    const d = dirIndex(dir);
    const content = this.#content();
    content.setCut(itemIndex, d, value);
    this.overlay.setControl(`cut-${itemIndex}-${DIRS[d]}`, content.item(itemIndex).cuts[d]);
    this.requestRender();
  }

  setOpacity(itemIndex, a) {
    const content = this.#content();
    content.setOpacity(itemIndex, a);
    this.overlay.setControl(`opacity-${itemIndex}`, content.item(itemIndex).opacity);
    this.requestRender();
  }

  setVisible(itemIndex, visible) {
    const content = this.#content();
    content.setVisible(itemIndex, visible);
    this.overlay.setControl(`visible-${itemIndex}`, visible);
    this.#showColorbars();
    this.requestRender();
  }

  #showColorbars() {
    const content = this.content;
    this.overlay.showColorbars(content ? content.fieldsShown().map((f) => content.fields[f]) : []);
  }

  /**
   * Picks the mesh at client coordinates: the nearest vertex of the hit
   * triangle (not cut away), shown in the pick box. Returns its info or null.
   */
  pick(clientX, clientY) {
    if (!this.content) return null;
    const rect = this.renderer.domElement.getBoundingClientRect();
    const ndc = new Vector2(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    this.raycaster.setFromCamera(ndc, this.camera);
    const hits = this.raycaster.intersectObjects(this.content.pickables(), false);
    for (const hit of hits) {
      const info = this.#hitInfo(hit);
      if (info) {
        this.#showPick(info);
        return info;
      }
    }
    this.#showPick(null);
    return null;
  }

  #showPick(info) {
    this.overlay.showPick(info ? info.text : null);
    this.marker.visible = !!info;
    if (info) {
      const attribute = this.marker.geometry.getAttribute('position');
      attribute.array.set(info.position);
      attribute.needsUpdate = true;
    }
    this.requestRender();
  }

  #hitInfo(hit) {
    const pick = hit.object.userData.pick;
    if (!pick || !hit.face) return null;
    const { a, b, c } = hit.face;
    const bary = hit.barycoord || new Vector3(1 / 3, 1 / 3, 1 / 3);
    const w = [bary.x, bary.y, bary.z];
    const verts = [a, b, c];
    // The hit point's own parameters: a point in the cut-away part does not count.
    if (pick.cut) {
      const cut = pick.cut.value.toArray();
      for (let d = 0; d < Math.min(pick.ndir, 3); d++) {
        const p = verts.reduce((s, v, k) => s + w[k] * pick.params[v * pick.ndir + d], 0);
        if (p > cut[d]) return null;
      }
    }
    const v = verts[w.indexOf(Math.max(...w))];
    const params = Array.from(pick.params.subarray(v * pick.ndir, (v + 1) * pick.ndir));
    const x = Array.from(pick.positions.subarray(3 * v, 3 * v + 3));
    const item = this.content.items[pick.item];
    const lines = [
      item.name,
      params.map((p, d) => `${DIRS[d] ?? `p${d}`} ${formatNumber(p)}`).join('  '),
      `x (${x.map(formatNumber).join(', ')})`,
    ];
    let value = null;
    if (pick.values && pick.field !== null) {
      value = pick.values[v];
      lines.push(`${this.content.fields[pick.field].name} ${formatNumber(value)}`);
    }
    return { item: pick.item, vertex: v, params, position: x, value, text: lines.join('\n') };
  }

  dispose() {
    if (this.disposed) return;
    this.disposed = true;
    if (this.#pending) cancelAnimationFrame(this.#pending);
    this.resizeObserver.disconnect();
    const canvas = this.renderer.domElement;
    canvas.removeEventListener('pointerdown', this.onPointerDown);
    canvas.removeEventListener('pointerup', this.onPointerUp);
    this.controls.dispose();
    if (this.content) {
      this.scene.remove(this.content.group);
      this.content.dispose();
      this.content = null;
    }
    this.marker.geometry.dispose();
    this.marker.material.dispose();
    this.renderer.dispose();
    this.renderer.forceContextLoss(); // browsers keep few live contexts (a notebook re-runs cells)
    canvas.remove();
    this.labelLayer.remove();
    this.overlay.dispose();
  }
}

/** Keeps what the user set (visibility, opacity, cuts) for the items that stay (same index and name). */
function carryState(old, content) {
  for (const item of content.items) {
    const before = old.items[item.index];
    if (!before || before.name !== item.name) continue;
    if (!before.visible) content.setVisible(item.index, false);
    if (before.opacity !== before.opacity0) content.setOpacity(item.index, before.opacity);
    if (before.cuts && item.cuts) {
      before.cuts.forEach((c, d) => {
        if (c < before.ranges[d][1]) content.setCut(item.index, d, c);
      });
    }
  }
}

/** Mounts a view of host.data (bytes, or a Promise of them) in el: Promise<View>. */
export async function mount(el, host = {}) {
  const view = new View(el, host);
  try {
    await view.update(host.data);
  } catch (e) {
    // The message stays shown in el; the GPU side goes.
    const message = el.dataset.bsolidError;
    view.dispose();
    showError(el, message ?? String(e));
    throw e;
  }
  return view;
}

/** The error box without a view (after a failed mount). */
function showError(el, message) {
  const doc = el.ownerDocument;
  const box = doc.createElement('div');
  box.dataset.testid = 'error';
  box.className = 'bsv-error-static';
  box.style.cssText = 'padding: 8px; color: #a00; background: #fff4f4; border: 1px solid #e99; font: 12px system-ui, sans-serif; white-space: pre-wrap;';
  box.textContent = message;
  el.appendChild(box);
  el.dataset.bsolidError = message;
}
