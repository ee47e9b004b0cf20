// The overlay of the view: item list (visibility, opacity, cuts), standard
// views, colour bars, pick info and errors. Plain DOM; the CSS is injected
// once per document.
import { DIRS } from './cap.js';
import { formatNumber, lutColor } from './colormap.js';

const STYLE_ID = 'bsolid-viewer-style';
const CSS = `
.bsv-root { position: absolute; inset: 0; pointer-events: none; font: 12px/1.35 system-ui, -apple-system, "Segoe UI", sans-serif; color: #222; }
.bsv-root > * { pointer-events: auto; position: absolute; background: rgba(255, 255, 255, 0.82); border: 1px solid rgba(0, 0, 0, 0.12); border-radius: 4px; }
.bsv-panel { top: 6px; left: 6px; max-width: 42%; max-height: calc(100% - 12px); overflow: auto; padding: 2px 6px 4px; }
.bsv-panel summary { cursor: pointer; user-select: none; color: #555; }
.bsv-title { font-weight: 600; margin: 2px 0; }
.bsv-item { margin: 3px 0; }
.bsv-item label { display: flex; align-items: center; gap: 4px; white-space: nowrap; }
.bsv-item .bsv-name { overflow: hidden; text-overflow: ellipsis; max-width: 12em; }
.bsv-row { display: flex; align-items: center; gap: 4px; margin-left: 18px; color: #555; }
.bsv-row span { width: 3.6em; }
.bsv-root input[type=range] { width: 90px; height: 14px; margin: 0; }
.bsv-views { top: 6px; right: calc(6px + var(--bsv-inset-right, 0px)); display: flex; gap: 2px; padding: 2px; }
.bsv-views button { font: inherit; padding: 1px 5px; border: 1px solid rgba(0, 0, 0, 0.15); border-radius: 3px; background: #fff; cursor: pointer; }
.bsv-views button:hover { background: #eef; }
.bsv-colorbar { right: calc(6px + var(--bsv-inset-right, 0px)); bottom: 6px; padding: 3px; display: flex; flex-direction: column; gap: 2px; }
.bsv-colorbar canvas { display: block; }
.bsv-pick { left: 6px; bottom: 6px; padding: 3px 6px; white-space: pre; font-family: ui-monospace, Menlo, Consolas, monospace; font-size: 11px; }
.bsv-error { left: 10px; right: calc(10px + var(--bsv-inset-right, 0px)); top: 40%; padding: 8px; color: #a00; background: #fff4f4; border-color: #e99; white-space: pre-wrap; }
.bsv-root [hidden] { display: none !important; }
`;

/** Adds a style sheet to the document once (by its id). */
export function injectStyle(doc, id = STYLE_ID, css = CSS) {
  if (doc.getElementById(id)) return;
  const style = doc.createElement('style');
  style.id = id;
  style.textContent = css;
  doc.head.appendChild(style);
}

/** An element with properties (testid, class, on* listeners, attributes) and children. */
export function h(doc, tag, props = {}, children = []) {
  const e = doc.createElement(tag);
  for (const [k, v] of Object.entries(props)) {
    if (k === 'testid') e.dataset.testid = v;
    else if (k === 'class') e.className = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else if (k in e) e[k] = v;
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

export const VIEWS = ['viewpoint', '+x', '-x', '+y', '-y', '+z', '-z'];

export class Overlay {
  /** handlers: {onView(name), onVisible(i, bool), onOpacity(i, a), onCut(i, d, c)}. */
  constructor(el, handlers) {
    const doc = el.ownerDocument;
    injectStyle(doc);
    this.doc = doc;
    this.handlers = handlers;
    this.inputs = new Map(); // testid -> input
    // The item list starts folded in a small view.
    this.panel = h(doc, 'details', { class: 'bsv-panel', open: !(el.clientWidth > 0 && el.clientWidth < 560) });
    this.views = h(doc, 'div', { class: 'bsv-views' }, VIEWS.map((name) => h(doc, 'button', {
      type: 'button',
      testid: `view-${name}`,
      textContent: name === 'viewpoint' ? 'ViewPoint' : name,
      title: name === 'viewpoint' ? "the scene's view point" : `look along ${name[0] === '+' ? '-' : '+'}${name[1]} (eye on the ${name} side)`,
      onclick: () => handlers.onView(name),
    })));
    this.colorbar = h(doc, 'div', { class: 'bsv-colorbar', testid: 'colorbar', hidden: true });
    this.pick = h(doc, 'div', { class: 'bsv-pick', testid: 'pick-info', hidden: true });
    this.error = h(doc, 'div', { class: 'bsv-error', testid: 'error', hidden: true });
    this.root = h(doc, 'div', { class: 'bsv-root' }, [this.panel, this.views, this.colorbar, this.pick, this.error]);
    el.appendChild(this.root);
  }

  /** The item list of a Content. */
  build(content) {
    const { doc, handlers } = this;
    this.inputs.clear();
    const rows = [h(doc, 'summary', { textContent: 'Items' })];
    if (content.scene.title) rows.push(h(doc, 'div', { class: 'bsv-title', textContent: String(content.scene.title) }));
    for (const item of content.items) {
      const i = item.index;
      const visible = this.#input(`visible-${i}`, { type: 'checkbox', checked: item.visible, title: `${item.name}: visible`, onchange: (e) => handlers.onVisible(i, e.target.checked) });
      const opacity = this.#input(`opacity-${i}`, {
        type: 'range', min: 0, max: 1, step: 0.01, value: item.opacity, title: `${item.name}: opacity`,
        oninput: (e) => handlers.onOpacity(i, Number(e.target.value)),
      });
      const children = [
        h(doc, 'label', {}, [visible, h(doc, 'span', { class: 'bsv-name', textContent: item.name, title: item.type })]),
        h(doc, 'div', { class: 'bsv-row' }, [h(doc, 'span', { textContent: 'opacity' }), opacity]),
      ];
      if (item.ranges) {
        item.ranges.forEach(([lo, hi], d) => {
          const cut = this.#input(`cut-${i}-${DIRS[d]}`, {
            type: 'range', min: lo, max: hi, step: (hi - lo) / 1000 || 'any', value: item.cuts[d], title: `${item.name}: cut to ${DIRS[d]} <= value`,
            oninput: (e) => handlers.onCut(i, d, Number(e.target.value)),
          });
          children.push(h(doc, 'div', { class: 'bsv-row' }, [h(doc, 'span', { textContent: `cut ${DIRS[d]}` }), cut]));
        });
      }
      rows.push(h(doc, 'div', { class: 'bsv-item' }, children));
    }
    this.panel.replaceChildren(...rows);
  }

  #input(testid, props) {
    const input = h(this.doc, 'input', { testid, 'aria-label': props.title, ...props });
    this.inputs.set(testid, input);
    return input;
  }

  /** Shows a programmatic change in its control. */
  setControl(testid, value) {
    const input = this.inputs.get(testid);
    if (!input) return;
    if (input.type === 'checkbox') input.checked = !!value;
    else input.value = String(value);
  }

  /** The colour bars of fields [{name, range, lut}]. */
  showColorbars(fields) {
    this.colorbar.replaceChildren(...fields.map((f) => colorbarCanvas(this.doc, f)));
    this.colorbar.hidden = fields.length === 0;
  }

  showPick(text) {
    this.pick.textContent = text || '';
    this.pick.hidden = !text;
  }

  showError(message) {
    this.error.textContent = message;
    this.error.hidden = false;
  }

  clearError() {
    this.error.hidden = true;
    this.error.textContent = '';
  }

  dispose() {
    this.root.remove();
  }
}

/** A small canvas: the field's name, the lut's gradient, the range's ends. */
function colorbarCanvas(doc, { name, range, lut }) {
  const W = 180;
  const H = 42;
  const ratio = doc.defaultView?.devicePixelRatio || 1;
  const canvas = doc.createElement('canvas');
  canvas.width = Math.round(W * ratio);
  canvas.height = Math.round(H * ratio);
  canvas.style.width = `${W}px`;
  canvas.style.height = `${H}px`;
  const lo = formatNumber(range[0]);
  const hi = formatNumber(range[1]);
  canvas.setAttribute('aria-label', `${name}: ${lo} to ${hi}`);
  canvas.title = `${name}: ${lo} .. ${hi}`;
  const g = canvas.getContext('2d');
  if (!g) return canvas;
  g.scale(ratio, ratio);
  g.font = '11px system-ui, sans-serif';
  g.fillStyle = '#222';
  g.textBaseline = 'top';
  g.textAlign = 'center';
  g.fillText(name, W / 2, 1);
  const x0 = 6;
  const x1 = W - 6;
  const rgb = [0, 0, 0];
  for (let x = x0; x < x1; x++) {
    lutColor(lut, (x - x0) / (x1 - x0 - 1), rgb);
    g.fillStyle = `rgb(${rgb.map((c) => Math.round(c * 255)).join(',')})`;
    g.fillRect(x, 15, 1, 11);
  }
  g.strokeStyle = 'rgba(0,0,0,0.35)';
  g.strokeRect(x0 - 0.5, 14.5, x1 - x0 + 1, 12);
  g.fillStyle = '#222';
  g.textAlign = 'left';
  g.fillText(lo, x0, 29);
  g.textAlign = 'right';
  g.fillText(hi, x1, 29);
  return canvas;
}
