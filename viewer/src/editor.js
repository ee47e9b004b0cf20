// Edit mode of a view (docs/edit-protocol.md): pick control points of the
// editable item's lattice, move them with a gizmo or typed coordinates,
// weights, knot insertion, degree elevation, undo/redo, save. The page sends
// edits through its host and draws the geometry the host sends back.
import { BufferAttribute, BufferGeometry, Object3D, Points, Vector3 } from 'three';
import { TransformControls } from 'three/examples/jsm/controls/TransformControls.js';
import { pointsMaterial } from './materials.js';
import { formatNumber } from './colormap.js';
import { h, injectStyle } from './ui.js';
import {
  carrySelection, centroid, clickSelection, flatIndex, FrameThrottle, isFresh, layerIndices, nearestPoint, netIndex, parseNumber,
} from './selection.js';

const DIRS = ['u', 'v', 'w'];
const PICK_RADIUS = 8; // CSS pixels from a lattice point that a click picks it
const SELECTED_COLOR = [0.05, 0.5, 1.0];
const SELECTED_SIZE = 14;
const SHOWN_INDICES = 12; // the selection box lists this many indices, then "..."
const WEIGHT_LOG_RANGE = 2; // the weight slider spans 10^-2 .. 10^2 (log scale)

const PANEL_WIDTH = 262; // CSS pixels at the view's right for the panel (the canvas takes the rest)
const STYLE_ID = 'bsolid-editor-style';
const CSS = `
.bsv-root > .bsv-edit { top: 0; right: 0; bottom: 0; width: ${PANEL_WIDTH - 13}px; overflow: auto; padding: 6px; border-radius: 0; border-width: 0 0 0 1px; background: #f7f7f9; }
.bsv-edit .bsv-head { display: flex; align-items: center; gap: 6px; font-weight: 600; margin-bottom: 3px; }
.bsv-edit .bsv-file { font-weight: normal; color: #555; overflow: hidden; text-overflow: ellipsis; white-space: nowrap; flex: 1; }
.bsv-edit .bsv-dirty { color: #d60; font-size: 14px; line-height: 1; }
.bsv-edit .bsv-er { display: flex; align-items: center; gap: 3px; margin: 3px 0; flex-wrap: wrap; }
.bsv-edit .bsv-er > span.bsv-lab { width: 3.5em; color: #555; flex: none; }
.bsv-edit input[type=text], .bsv-edit input[type=number] { font: inherit; width: 4.6em; padding: 0 2px; box-sizing: border-box; }
.bsv-edit input.bsv-coord { width: 5.2em; }
.bsv-edit input[type=range] { width: 80px; }
.bsv-edit select, .bsv-edit button { font: inherit; padding: 0 4px; }
.bsv-edit button { border: 1px solid rgba(0, 0, 0, 0.2); border-radius: 3px; background: #fff; cursor: pointer; }
.bsv-edit button:hover:not(:disabled) { background: #eef; }
.bsv-edit button:disabled { color: #aaa; cursor: default; }
.bsv-edit .bsv-sel { color: #333; font-family: ui-monospace, Menlo, Consolas, monospace; font-size: 11px; word-break: break-all; margin: 2px 0 4px; }
.bsv-edit .bsv-msg { margin: 3px 0; padding: 4px 6px; border-radius: 3px; white-space: pre-wrap; }
.bsv-edit .bsv-err { color: #a00; background: #fff0f0; border: 1px solid #e99; }
.bsv-edit .bsv-warn { color: #840; background: #fff8e6; border: 1px solid #eb8; }
.bsv-edit .bsv-status { color: #555; min-height: 1.2em; }
`;


const isTextInput = (t) => t && (t.tagName === 'INPUT' || t.tagName === 'TEXTAREA' || t.tagName === 'SELECT' || t.isContentEditable);

/**
 * The editor of a mounted view. `host`: {send, on}; `early`: the events that
 * came while the view was mounting ({firstSeq, geometry, state, error}).
 * options: {title: prefix document.title with "* " while dirty (default
 * true), beforeunload: warn on leaving while dirty (default true)}.
 */
export class Editor {
  constructor(view, host, { seq = 0, early = {}, title = true, beforeunload = true } = {}) {
    this.view = view;
    this.host = host;
    this.seq = seq; // the last seq sent
    this.drawnSeq = early.firstSeq ?? null; // the seq of the geometry drawn
    this.acceptedSeq = this.drawnSeq; // the latest geometry being drawn
    this.structural = []; // seqs of knot insertions and degree elevations (their nets are new)
    this.state = { dirty: false, can_undo: false, can_redo: false, file: null, warning: null };
    this.selected = []; // flat indices, sorted
    this.net = null; // {shape, points, weights, item, domain, degree, rational}
    this.drag = null;
    this.settling = null; // a released drag until its final geometry is drawn
    this.disposed = false;
    this.options = { title, beforeunload };
    const doc = view.el.ownerDocument;
    this.doc = doc;
    this.baseTitle = doc.title;
    if (this.drawnSeq !== null) view.el.dataset.bsolidGeometrySeq = String(this.drawnSeq);

    this.#buildScene();
    this.#buildPanel();
    this.unsubscribe = [
      host.on('geometry', (bytes, s) => this.onGeometry(bytes, s)),
      host.on('state', (msg) => this.onState(msg)),
      host.on('error', (msg) => this.onError(msg)),
      host.on('saved', (msg) => this.onSaved(msg)),
    ].filter((u) => typeof u === 'function');

    this.onKeyDown = (e) => this.#key(e);
    doc.addEventListener('keydown', this.onKeyDown);
    this.onBeforeUnload = (e) => {
      if (!this.state.dirty) return undefined;
      e.preventDefault();
      e.returnValue = ''; // older browsers need a value
      return '';
    };
    if (beforeunload) doc.defaultView.addEventListener('beforeunload', this.onBeforeUnload);
    // A click on the canvas focuses it, so that the keys (Ctrl+Z) reach the editor.
    const canvas = view.renderer.domElement;
    canvas.tabIndex = 0;
    this.onCanvasDown = () => canvas.focus({ preventScroll: true });
    canvas.addEventListener('pointerdown', this.onCanvasDown);
    view.clickHandler = (e) => this.#click(e);

    this.#refreshNet();
    if (early.state) this.onState(early.state);
    if (early.error) this.onError(early.error);
    if (early.geometry) this.onGeometry(early.geometry.bytes, early.geometry.seq);
  }

  // ---- messages --------------------------------------------------------

  /** Sends one message with the next seq; returns the seq. */
  send(op, fields = {}) {
    const seq = ++this.seq;
    this.host.send({ seq, op, ...fields });
    return seq;
  }

  async onGeometry(bytes, seq) {
    if (this.disposed || !isFresh(seq, this.acceptedSeq)) return; // a stale reply: a later one is drawn or coming
    const previous = this.acceptedSeq;
    this.acceptedSeq = seq;
    try {
      await this.view.update(bytes);
    } catch {
      return; // the view shows the error
    }
    if (this.disposed || seq !== this.acceptedSeq) return; // overtaken while it decoded
    const clear = this.structural.some((s) => s <= seq && (previous === null || s > previous));
    this.drawnSeq = seq;
    this.view.el.dataset.bsolidGeometrySeq = String(seq);
    this.#refreshNet({ clear });
  }

  onState(msg) {
    this.state = { ...this.state, ...msg };
    this.#showError(null);
    this.#showWarning(msg.warning || null);
    this.undoButton.disabled = !msg.can_undo;
    this.redoButton.disabled = !msg.can_redo;
    this.fileLabel.textContent = msg.file ? String(msg.file) : '';
    this.fileLabel.title = msg.file ? String(msg.file) : '';
    const dirty = !!msg.dirty;
    this.dirtyMark.hidden = !dirty;
    this.dirtyMark.textContent = dirty ? '\u25cf' : '';
    this.panel.dataset.dirty = dirty ? '1' : '0';
    if (this.options.title) this.doc.title = dirty ? `* ${this.baseTitle}` : this.baseTitle;
    this.exportButton.hidden = !this.state.mesh;
  }

  #askExportName() {
    this.exportRow.hidden = false;
    if (!this.exportName.value) {
      const mesh = String(this.state.mesh || 'mesh.stl');
      const dot = mesh.lastIndexOf('.');
      this.exportName.value = dot > 0 ? `${mesh.slice(0, dot)}-deformed${mesh.slice(dot)}` : `${mesh}-deformed.stl`;
    }
    this.exportName.focus();
    this.exportName.select();
  }

  #exportMesh() {
    const name = this.exportName.value.trim();
    if (!name || this.drag) return;
    this.status.textContent = '';
    this.send('export_mesh', { name });
    this.exportRow.hidden = true;
  }

  onError(msg) {
    this.#showError(String(msg && msg.message ? msg.message : msg));
    if (this.settling && msg && msg.seq === this.settling.seq) this.settling = null; // the drag was refused: back
    this.#showHighlight();
    // A refused move leaves the points where they were: the gizmo goes back to them.
    if (!this.drag) this.#placeGizmo();
    this.#refreshFields();
  }

  onSaved(msg) {
    this.status.textContent = `saved ${msg.file ?? ''}`.trim();
  }

  // ---- the scene: selection highlight and gizmo ------------------------

  #buildScene() {
    const view = this.view;
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new BufferAttribute(new Float32Array(0), 3));
    this.highlight = new Points(geometry, pointsMaterial({ color: SELECTED_COLOR, size: SELECTED_SIZE, pixelRatio: view.renderer.getPixelRatio(), opacity: 1 }));
    Object.assign(this.highlight.material, { depthTest: false, depthWrite: false, transparent: true });
    this.highlight.renderOrder = 11;
    this.highlight.frustumCulled = false;
    view.scene.add(this.highlight);

    this.anchor = new Object3D();
    view.scene.add(this.anchor);
    const tc = new TransformControls(view.camera, view.renderer.domElement);
    tc.setMode('translate');
    tc.setSpace('world');
    tc.setSize(0.9);
    this.gizmo = tc;
    this.gizmoHelper = tc.getHelper();
    view.scene.add(this.gizmoHelper);
    this.throttle = new FrameThrottle((by) => this.#sendMove(by, false));
    tc.addEventListener('change', () => view.requestRender());
    tc.addEventListener('dragging-changed', (e) => {
      view.controls.enabled = !e.value; // no orbiting while the gizmo drags
      view.setInteracting(e.value);
      if (e.value) this.#dragStart();
      else this.#dragEnd();
    });
    tc.addEventListener('objectChange', () => this.#dragMove());
  }

  #offset() {
    return this.anchor.position.clone().sub(this.drag.start).toArray();
  }

  #dragStart() {
    if (!this.selected.length || !this.net) return;
    const { points } = this.net;
    this.drag = {
      start: this.anchor.position.clone(),
      indices: this.selected.map((f) => netIndex(f, this.net.shape)),
      flat: [...this.selected],
      positions: Float64Array.from(this.selected.flatMap((f) => [points[3 * f], points[3 * f + 1], points[3 * f + 2]])),
      sent: false,
    };
  }

  #dragMove() {
    if (!this.drag) return;
    const by = this.#offset();
    this.#showHighlight();
    this.throttle.push(by);
    this.#refreshFields();
  }

  #dragEnd() {
    const drag = this.drag;
    if (!drag) return;
    this.throttle.flush(); // the last position goes as the final one
    const by = this.#offset();
    const moved = by.some((x) => x !== 0);
    // Until the final move's geometry is drawn, the points are shown where the drag left them
    // (a preview's geometry still on its way does not pull them back).
    this.settling = moved || drag.sent ? { ...drag, by, seq: this.#sendMove(by, true) } : null;
    this.drag = null;
  }

  #sendMove(by, final) {
    const drag = this.drag;
    if (!drag) return null;
    drag.sent = true;
    return this.send('move', { indices: drag.indices, by, final });
  }

  /** The drag (or the released one still settling) whose moved positions are shown. */
  #moving() {
    if (this.drag) return { drag: this.drag, by: this.#offset() };
    const st = this.settling;
    if (st && !(this.drawnSeq !== null && this.drawnSeq >= st.seq)) return { drag: st, by: st.by };
    this.settling = null;
    return null;
  }

  /** The selected points (moved during a drag). */
  #showHighlight() {
    const net = this.net;
    const n = net ? this.selected.length : 0;
    const pos = new Float32Array(3 * n);
    const moving = this.#moving();
    if (moving && moving.drag.flat.length === n) {
      const { drag, by } = moving;
      for (let s = 0; s < n; s++) for (let a = 0; a < 3; a++) pos[3 * s + a] = drag.positions[3 * s + a] + by[a];
    } else {
      this.selected.forEach((f, s) => {
        for (let a = 0; a < 3; a++) pos[3 * s + a] = net.points[3 * f + a];
      });
    }
    const geometry = this.highlight.geometry;
    geometry.setAttribute('position', new BufferAttribute(pos, 3));
    geometry.setDrawRange(0, pos.length / 3);
    this.view.requestRender();
  }

  #placeGizmo() {
    if (!this.net || !this.selected.length) {
      this.gizmo.detach();
    } else {
      const moving = this.#moving();
      if (moving) this.anchor.position.copy(moving.drag.start).add(new Vector3().fromArray(moving.by));
      else this.anchor.position.fromArray(centroid(this.net.points, this.selected));
      this.anchor.updateMatrixWorld();
      if (this.gizmo.object !== this.anchor) this.gizmo.attach(this.anchor);
      // Its handles where it is drawn now, not at the next frame: a pointerdown may come first.
      this.view.camera.updateMatrixWorld();
      this.gizmoHelper.updateMatrixWorld(true);
    }
    this.view.requestRender();
  }

  // ---- the net of the drawn geometry -----------------------------------

  #refreshNet({ clear = false } = {}) {
    const content = this.view.content;
    const e = content && content.manifest.edit;
    const oldShape = this.net ? this.net.shape : null;
    if (!e) {
      this.net = null;
      this.selected = [];
    } else {
      this.net = {
        item: e.item,
        shape: e.shape,
        points: content.arrays[e.points],
        weights: content.arrays[e.weights],
        domain: Array.isArray(e.domain) ? e.domain : [[0, 1], [0, 1], [0, 1]],
        degree: e.degree,
        rational: e.rational,
      };
      this.selected = carrySelection(this.selected, oldShape, e.shape, { clear });
    }
    const shape = this.net ? this.net.shape : [1, 1, 1];
    const d = DIRS.indexOf(this.layerDir.value);
    this.layerIndex.max = String(shape[d] - 1);
    if (Number(this.layerIndex.value) > shape[d] - 1) this.layerIndex.value = String(shape[d] - 1);
    this.netLabel.textContent = this.net ? `net ${shape.join(' \u00d7 ')}, degree ${(this.net.degree || []).join(', ')}${this.net.rational ? ', rational' : ''}` : '';
    if (!this.knotValue.value || this.doc.activeElement !== this.knotValue) this.#defaultKnot();
    this.#selectionChanged();
  }

  #defaultKnot() {
    if (!this.net) return;
    const [lo, hi] = this.net.domain[DIRS.indexOf(this.knotDir.value)];
    this.knotValue.placeholder = `${formatNumber(lo)} .. ${formatNumber(hi)}`;
    if (!this.knotValue.value) this.knotValue.value = String((lo + hi) / 2);
  }

  // ---- selection -------------------------------------------------------

  /** Selects control points by (i, j, k) (the test hook); out-of-range ones are refused. */
  selectIndices(list) {
    if (!this.net) throw new Error('the scene has no editable item');
    const shape = this.net.shape;
    const flat = list.map((ijk) => {
      if (!Array.isArray(ijk) || ijk.length !== 3 || ijk.some((x, d) => !(Number.isInteger(x) && x >= 0 && x < shape[d]))) {
        throw new Error(`control point ${JSON.stringify(ijk)} is not in the net ${JSON.stringify(shape)}`);
      }
      return flatIndex(ijk, shape);
    });
    this.setSelection([...new Set(flat)].sort((a, b) => a - b));
  }

  /** The selection as (i, j, k). */
  selection() {
    return this.net ? this.selected.map((f) => netIndex(f, this.net.shape)) : [];
  }

  setSelection(flat) {
    if (this.drag) return; // not while dragging
    this.settling = null;
    this.selected = flat;
    this.#selectionChanged();
  }

  #selectionChanged() {
    const list = this.selection();
    const n = list.length;
    const shown = list.slice(0, SHOWN_INDICES).map((ijk) => `(${ijk.join(',')})`).join(' ');
    this.selBox.textContent = n ? `${n} selected: ${shown}${n > SHOWN_INDICES ? ' \u2026' : ''}` : 'nothing selected (click a control point; shift-click adds)';
    this.selBox.dataset.count = String(n);
    this.selBox.dataset.indices = JSON.stringify(list);
    for (const b of [this.coordApply, this.weightApply, this.weightSlider, this.weightValue, ...this.coords]) b.disabled = n === 0;
    this.coordLabel.textContent = n > 1 ? 'offset' : 'position';
    this.#showHighlight();
    if (!this.drag) this.#placeGizmo();
    this.#refreshFields(true);
  }

  /** The number fields: the one point's exact position or a zero offset, the selection's weight. */
  #refreshFields(force = false) {
    const net = this.net;
    const n = this.selected.length;
    const active = this.doc.activeElement;
    const put = (input, value) => {
      if (force || input !== active) input.value = value;
    };
    if (!net || n === 0) {
      this.coords.forEach((c) => put(c, ''));
      put(this.weightValue, '');
      return;
    }
    if (n === 1) {
      const f = this.selected[0];
      const moving = this.#moving();
      this.coords.forEach((c, a) => put(c, String(moving ? moving.drag.positions[a] + moving.by[a] : net.points[3 * f + a])));
    } else {
      this.coords.forEach((c, a) => put(c, this.drag ? String(this.#offset()[a]) : '0'));
    }
    const w = this.selected.map((f) => net.weights[f]);
    const same = w.every((x) => x === w[0]);
    put(this.weightValue, same ? String(w[0]) : '');
    this.weightValue.placeholder = same ? '' : 'mixed';
    const s = Math.log10(same ? w[0] : w.reduce((a, b) => a + b, 0) / w.length);
    if (force || this.weightSlider !== active) this.weightSlider.value = String(Math.max(-WEIGHT_LOG_RANGE, Math.min(WEIGHT_LOG_RANGE, s)));
  }

  #click(e) {
    if (this.gizmo.dragging || this.drag) return true; // the end of a gizmo drag, not a click
    if (!this.net) return false;
    const hit = this.pickPoint(e.clientX, e.clientY);
    const next = clickSelection(this.selected, hit, e.shiftKey);
    this.setSelection(next);
    return hit !== null; // a lattice point: no surface pick
  }

  /** The flat index of the lattice point nearest to client (x, y) within a few pixels, or null. */
  pickPoint(clientX, clientY) {
    const net = this.net;
    if (!net) return null;
    const screen = this.#screenPoints();
    return nearestPoint(screen, clientX, clientY, PICK_RADIUS);
  }

  #screenPoints() {
    const { points } = this.net;
    const camera = this.view.camera;
    camera.updateMatrixWorld();
    const rect = this.view.renderer.domElement.getBoundingClientRect();
    const n = points.length / 3;
    const out = new Float64Array(2 * n);
    const v = new Vector3();
    for (let f = 0; f < n; f++) {
      v.set(points[3 * f], points[3 * f + 1], points[3 * f + 2]).project(camera);
      if (!(v.z >= -1 && v.z <= 1)) {
        out[2 * f] = NaN;
        out[2 * f + 1] = NaN;
      } else {
        out[2 * f] = rect.left + ((v.x + 1) / 2) * rect.width;
        out[2 * f + 1] = rect.top + ((1 - v.y) / 2) * rect.height;
      }
    }
    return out;
  }

  /** The gizmo's centre in client pixels ({x, y}), or null without a selection (the test hook). */
  gizmoScreenPosition() {
    if (!this.gizmo.object) return null;
    const rect = this.view.renderer.domElement.getBoundingClientRect();
    this.view.camera.updateMatrixWorld();
    const v = this.anchor.position.clone().project(this.view.camera);
    return { x: rect.left + ((v.x + 1) / 2) * rect.width, y: rect.top + ((1 - v.y) / 2) * rect.height };
  }

  // ---- the panel -------------------------------------------------------

  #buildPanel() {
    const doc = this.doc;
    injectStyle(doc, STYLE_ID, CSS);
    const button = (testid, text, onclick, title = '') => h(doc, 'button', { type: 'button', testid, textContent: text, onclick, title });
    const dirSelect = (testid, title, onchange) => h(doc, 'select', { testid, title, 'aria-label': title, onchange }, DIRS.map((d) => h(doc, 'option', { value: d, textContent: d })));
    const text = (testid, title, extra = {}) => h(doc, 'input', { type: 'text', testid, title, 'aria-label': title, inputMode: 'decimal', spellcheck: false, ...extra });
    const onEnter = (fn) => (e) => {
      if (e.key === 'Enter') {
        e.preventDefault();
        fn();
      }
    };

    this.dirtyMark = h(doc, 'span', { class: 'bsv-dirty', testid: 'dirty', title: 'unsaved changes', hidden: true });
    this.fileLabel = h(doc, 'span', { class: 'bsv-file' });
    this.errorBox = h(doc, 'div', { class: 'bsv-msg bsv-err', testid: 'edit-error', hidden: true, role: 'alert' });
    this.warningBox = h(doc, 'div', { class: 'bsv-msg bsv-warn', testid: 'edit-warning', hidden: true, role: 'status' });
    this.netLabel = h(doc, 'div', { class: 'bsv-status' });
    this.selBox = h(doc, 'div', { class: 'bsv-sel', testid: 'selection' });

    this.layerDir = dirSelect('select-layer-dir', 'the layer\'s direction', () => this.#refreshNet());
    this.layerIndex = h(doc, 'input', { type: 'number', testid: 'select-layer-index', title: 'the layer\'s index', 'aria-label': 'layer index', min: 0, step: 1, value: '0' });
    const layerButton = button('select-layer', 'Select layer', () => this.#selectLayer(), 'select every control point of this layer');

    this.coordLabel = h(doc, 'span', { class: 'bsv-lab', textContent: 'position' });
    this.coords = ['x', 'y', 'z'].map((c) => text(`coord-${c}`, c, { class: 'bsv-coord', onkeydown: onEnter(() => this.#applyCoords()) }));
    this.coordApply = button('coord-apply', 'Apply', () => this.#applyCoords(), 'one point: put it there; several: move them by this offset');

    this.weightSlider = h(doc, 'input', {
      type: 'range', testid: 'weight-slider', title: 'weight (log scale)', 'aria-label': 'weight', min: -WEIGHT_LOG_RANGE, max: WEIGHT_LOG_RANGE, step: 0.01, value: 0,
      oninput: (e) => { this.weightValue.value = String(Number((10 ** Number(e.target.value)).toPrecision(4))); },
      onchange: () => this.#applyWeight(),
    });
    this.weightValue = text('weight-value', 'weight', { onkeydown: onEnter(() => this.#applyWeight()) });
    this.weightApply = button('weight-apply', 'Set', () => this.#applyWeight(), 'set the weight of the selected points');

    this.knotDir = dirSelect('knot-dir', 'the direction of the knot insertion or degree elevation', () => {
      this.knotValue.value = '';
      this.#defaultKnot();
    });
    this.knotValue = text('knot-value', 'the knot to insert', { onkeydown: onEnter(() => this.#insertKnot()) });
    const insert = button('insert-knot', 'Insert knot', () => this.#insertKnot(), 'knot insertion: the shape does not move, the net gets a layer');
    const elevate = button('elevate-degree', 'Elevate degree', () => this.send('elevate_degree', { direction: this.knotDir.value }), 'degree elevation by one: the shape does not move');

    this.undoButton = button('undo', 'Undo', () => this.undo(), 'Ctrl+Z');
    this.redoButton = button('redo', 'Redo', () => this.redo(), 'Ctrl+Shift+Z, Ctrl+Y');
    this.undoButton.disabled = true;
    this.redoButton.disabled = true;
    const save = button('save', 'Save', () => this.save(), 'write the file it was loaded from (Ctrl+S)');
    const saveAs = button('save-as', 'Save as\u2026', () => this.#askName(), 'write a new file beside it');
    this.saveAsName = text('save-as-name', 'the new file\'s name (name.json)', {
      inputMode: 'text',
      onkeydown: (e) => {
        if (e.key === 'Enter') { e.preventDefault(); this.#saveAs(); }
        if (e.key === 'Escape') { e.preventDefault(); this.saveAsRow.hidden = true; }
      },
    });
    this.saveAsName.style.width = '9em';
    this.saveAsRow = h(doc, 'div', { class: 'bsv-er', hidden: true }, [
      this.saveAsName,
      button('save-as-ok', 'OK', () => this.#saveAs()),
      button('save-as-cancel', 'Cancel', () => { this.saveAsRow.hidden = true; }),
    ]);
    // Free-form deformation (bsolid edit LATTICE --mesh MESH): the embedded
    // mesh follows the lattice; Export mesh writes it deformed, beside it.
    this.exportName = text('export-mesh-name', 'the deformed mesh\'s file name (name.stl, .obj, ...)', {
      inputMode: 'text',
      onkeydown: (e) => {
        if (e.key === 'Enter') { e.preventDefault(); this.#exportMesh(); }
        if (e.key === 'Escape') { e.preventDefault(); this.exportRow.hidden = true; }
      },
    });
    this.exportName.style.width = '9em';
    this.exportButton = button('export-mesh', 'Export mesh\u2026', () => this.#askExportName(), 'write the deformed mesh to a new file beside the lattice');
    this.exportButton.hidden = true;
    this.exportRow = h(doc, 'div', { class: 'bsv-er', hidden: true }, [
      this.exportName,
      button('export-mesh-ok', 'OK', () => this.#exportMesh()),
      button('export-mesh-cancel', 'Cancel', () => { this.exportRow.hidden = true; }),
    ]);
    this.status = h(doc, 'div', { class: 'bsv-status', testid: 'edit-status' });

    const row = (label, children) => h(doc, 'div', { class: 'bsv-er' }, [
      ...(label === null ? [] : [typeof label === 'string' ? h(doc, 'span', { class: 'bsv-lab', textContent: label }) : label]),
      ...children,
    ]);
    this.panel = h(doc, 'div', { class: 'bsv-edit', testid: 'edit-panel' }, [
      h(doc, 'div', { class: 'bsv-head' }, [h(doc, 'span', { textContent: 'Edit' }), this.dirtyMark, this.fileLabel]),
      this.errorBox,
      this.warningBox,
      this.netLabel,
      this.selBox,
      row('layer', [this.layerDir, this.layerIndex, layerButton]),
      row(this.coordLabel, [...this.coords]),
      row(null, [h(doc, 'span', { class: 'bsv-lab' }), this.coordApply]),
      row('weight', [this.weightSlider, this.weightValue, this.weightApply]),
      row('knot', [this.knotDir, this.knotValue, insert]),
      row(null, [h(doc, 'span', { class: 'bsv-lab' }), elevate]),
      row(null, [this.undoButton, this.redoButton, save, saveAs]),
      this.saveAsRow,
      row(null, [this.exportButton]),
      this.exportRow,
      this.status,
    ]);
    this.view.overlay.root.appendChild(this.panel);
    this.view.setInsetRight(PANEL_WIDTH);
  }

  #showError(message) {
    this.errorBox.textContent = message || '';
    this.errorBox.hidden = !message;
    if (message) this.view.el.dataset.bsolidEditError = message;
    else delete this.view.el.dataset.bsolidEditError;
  }

  #showWarning(message) {
    this.warningBox.textContent = message || '';
    this.warningBox.hidden = !message;
  }

  #selectLayer() {
    if (!this.net) return;
    const d = DIRS.indexOf(this.layerDir.value);
    const index = parseNumber(this.layerIndex.value);
    try {
      this.setSelection(layerIndices(this.net.shape, d, index));
    } catch (e) {
      this.#showError(e.message);
    }
  }

  #applyCoords() {
    if (!this.net || !this.selected.length) return;
    const values = this.coords.map((c) => parseNumber(c.value));
    if (values.some((x) => x === null)) {
      this.#showError(`${this.coordLabel.textContent}: x, y and z must be numbers`);
      return;
    }
    const indices = this.selection();
    if (indices.length === 1) this.send('set', { indices, position: values });
    else if (values.some((x) => x !== 0)) this.send('move', { indices, by: values, final: true });
  }

  #applyWeight() {
    if (!this.net || !this.selected.length) return;
    const value = parseNumber(this.weightValue.value);
    // A finite number goes to the host, which validates it (w > 0) and says why it refuses.
    if (value === null) {
      this.#showError(`weight: ${JSON.stringify(this.weightValue.value)} is not a number`);
      return;
    }
    this.send('weight', { indices: this.selection(), value });
  }

  #insertKnot() {
    const value = parseNumber(this.knotValue.value);
    if (value === null) {
      this.#showError(`knot: ${JSON.stringify(this.knotValue.value)} is not a number`);
      return;
    }
    this.structural.push(this.send('insert_knot', { direction: this.knotDir.value, value }));
  }

  // Not while a drag goes on: its final move comes first.
  undo() {
    if (!this.drag) this.send('undo');
  }

  redo() {
    if (!this.drag) this.send('redo');
  }

  save() {
    if (this.drag) return;
    this.status.textContent = '';
    this.send('save');
  }

  #askName() {
    this.saveAsRow.hidden = false;
    if (!this.saveAsName.value) {
      const file = this.state.file ? String(this.state.file) : 'solid.json';
      this.saveAsName.value = file.replace(/(\.json)?$/i, '-edited.json');
    }
    this.saveAsName.focus();
    this.saveAsName.select();
  }

  #saveAs() {
    const name = this.saveAsName.value.trim();
    if (!name) return;
    this.status.textContent = '';
    this.send('save_as', { name });
    this.saveAsRow.hidden = true;
  }

  #key(e) {
    if (this.disposed) return;
    const t = e.target;
    const el = this.view.el;
    const doc = this.doc;
    const ours = t === doc.body || t === doc.documentElement || t === doc || (t && el.contains(t));
    if (!ours || isTextInput(t)) return;
    if (!(e.ctrlKey || e.metaKey) || e.altKey) return;
    const k = e.key.toLowerCase();
    if (k === 'z' && !e.shiftKey) this.undo();
    else if ((k === 'z' && e.shiftKey) || k === 'y') this.redo();
    else if (k === 's' && !e.shiftKey) this.save();
    else return;
    e.preventDefault();
  }

  dispose() {
    if (this.disposed) return;
    this.disposed = true;
    this.throttle.flush();
    for (const u of this.unsubscribe) u();
    this.doc.removeEventListener('keydown', this.onKeyDown);
    this.doc.defaultView.removeEventListener('beforeunload', this.onBeforeUnload);
    this.view.renderer.domElement.removeEventListener('pointerdown', this.onCanvasDown);
    this.view.clickHandler = null;
    if (this.options.title) this.doc.title = this.baseTitle;
    this.gizmo.detach();
    this.gizmo.dispose();
    this.view.scene.remove(this.gizmoHelper, this.highlight, this.anchor);
    this.gizmoHelper.traverse((o) => {
      if (o.geometry) o.geometry.dispose();
      if (o.material) o.material.dispose();
    });
    this.highlight.geometry.dispose();
    this.highlight.material.dispose();
    this.panel.remove();
    this.view.setInsetRight(0);
  }
}

/**
 * Mounts an editing view of the host's geometry in el: Promise<View> (with
 * selectIndices, selection, gizmoScreenPosition and editor). Sends `hello`.
 * Without a host that sends, or without "edit" in the manifest, a plain view.
 */
export async function startEditor(el, host, mount, options = {}) {
  if (!host || typeof host.send !== 'function' || typeof host.on !== 'function') return mount(el, host || {});
  // Listen before hello: the answer may come while the view mounts.
  const early = { firstSeq: null, geometry: null, state: null, error: null };
  const off = [
    host.on('geometry', (bytes, seq) => {
      if (early.firstSeq === null) early.firstSeq = seq;
      else if (isFresh(seq, early.geometry ? early.geometry.seq : early.firstSeq)) early.geometry = { bytes, seq };
    }),
    host.on('state', (msg) => { early.state = msg; early.error = null; }),
    host.on('error', (msg) => { early.error = msg; }),
  ].filter((u) => typeof u === 'function');
  const hello = 1;
  host.send({ seq: hello, op: 'hello' });
  let view;
  try {
    view = await mount(el, host);
  } finally {
    for (const u of off) u();
  }
  if (!view.content || !view.content.manifest.edit) return view; // nothing to edit: a view
  const editor = new Editor(view, host, { ...options, seq: hello, early });
  view.editor = editor;
  view.selectIndices = (list) => editor.selectIndices(list);
  view.selection = () => editor.selection();
  view.gizmoScreenPosition = () => editor.gizmoScreenPosition();
  const dispose = view.dispose.bind(view);
  view.dispose = () => {
    editor.dispose();
    dispose();
  };
  return view;
}

