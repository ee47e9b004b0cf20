// The three.js objects of a decoded scene: one group per item, its parts,
// its cut state and caps. No DOM.
import {
  BufferAttribute, BufferGeometry, Group, InstancedInterleavedBuffer, InterleavedBufferAttribute, LineSegments, Mesh, Points,
} from 'three';
import { LineSegments2 } from 'three/examples/jsm/lines/LineSegments2.js';
import { LineSegmentsGeometry } from 'three/examples/jsm/lines/LineSegmentsGeometry.js';
import { capMesh, closedDirections } from './cap.js';
import { linearColors, mapValues } from './colormap.js';
import { repairNormals } from './normals.js';
import { axisTicks, boxEdges, cutVector, NO_CUT, paramsVec3 } from './segments.js';
import { axesMaterial, boxMaterial, cutUniform, lineMaterial, meshMaterial, pointsMaterial, setOpacity } from './materials.js';

const clamp01 = (x) => Math.min(1, Math.max(0, x));

export class Content {
  /**
   * decoded: {manifest, arrays} from decode(); ctx: {resolution (a Vector2
   * kept at the canvas's CSS size), pixelRatio}.
   */
  constructor({ manifest, arrays }, ctx) {
    this.manifest = manifest;
    this.arrays = arrays;
    this.ctx = ctx;
    this.scene = manifest.scene || {};
    this.lighting = this.scene.lighting !== false;
    this.fields = (manifest.fields || []).map((f) => ({ name: String(f.name ?? ''), range: f.range, lut: arrays[f.lut] }));
    this.group = new Group();
    this.items = (manifest.items || []).map((item, index) => this.#buildItem(item, index));
    if (this.scene.boxed && this.scene.bounds) {
      const geometry = new BufferGeometry();
      geometry.setAttribute('position', new BufferAttribute(boxEdges(this.scene.bounds), 3));
      this.box = new LineSegments(geometry, boxMaterial());
      this.group.add(this.box);
    }
    // the stills' axes: three box edges and tick labels (the labels are the
    // page's: positions here, text drawn by the view)
    this.axisLabels = [];
    if (this.scene.axes && this.scene.bounds) {
      const { lines, labels } = axisTicks(this.scene.bounds);
      const geometry = new BufferGeometry();
      geometry.setAttribute('position', new BufferAttribute(lines, 3));
      this.axes = new LineSegments(geometry, axesMaterial());
      this.group.add(this.axes);
      this.axisLabels = labels;
    }
  }

  #buildItem(item, index) {
    const opacity0 = Number.isFinite(item.opacity) ? clamp01(item.opacity) : 1;
    const state = {
      index,
      name: String(item.name ?? `item ${index}`),
      type: String(item.type ?? ''),
      opacity0,
      opacity: opacity0,
      visible: true,
      group: new Group(),
      parts: [],
      fieldsUsed: new Set(),
      volume: null,
      ranges: null,
      cuts: null,
      cut: null,
      caps: [null, null, null],
    };
    const vol = item.volume;
    if (vol) {
      const samples = vol.samples.map((b) => this.arrays[b]);
      state.volume = {
        shape: vol.shape,
        samples,
        positions: this.arrays[vol.positions],
        values: vol.field !== undefined && vol.field !== null ? this.arrays[vol.values] : undefined,
        field: vol.field ?? null,
        color: vol.color || item.parts.find((p) => p.kind === 'mesh')?.color || [0.7, 0.7, 0.7],
      };
      state.volume.closed = closedDirections(state.volume);
      state.ranges = [0, 1, 2].map((d) => {
        const dom = item.domain && item.domain[d];
        return Array.isArray(dom) && dom.length === 2 ? [dom[0], dom[1]] : [samples[d][0], samples[d][samples[d].length - 1]];
      });
      state.cuts = state.ranges.map((r) => r[1]);
      state.cut = cutUniform();
      if (state.volume.field !== null) state.fieldsUsed.add(state.volume.field);
    }
    for (const part of item.parts) {
      const built = this.#buildPart(part, state);
      if (built) {
        state.parts.push(built);
        state.group.add(built.object);
      }
    }
    this.group.add(state.group);
    return state;
  }

  #buildPart(part, item) {
    const A = this.arrays;
    const positions = A[part.positions];
    const color = Array.isArray(part.color) ? part.color : [0.6, 0.6, 0.6];
    const base = Number.isFinite(part.opacity) ? clamp01(part.opacity) : 1;
    const opacity = this.#opacity(base, item);
    const params = part.params !== undefined && part.params !== null ? A[part.params] : null;
    const ndir = params ? this.manifest.buffers[part.params].shape[1] : 0;
    const cut = params && item.cut ? item.cut : null;
    if (part.kind === 'mesh') {
      const geometry = new BufferGeometry();
      geometry.setAttribute('position', new BufferAttribute(positions, 3));
      const hasNormals = part.normals !== undefined && part.normals !== null;
      if (hasNormals) geometry.setAttribute('normal', new BufferAttribute(repairNormals(positions, A[part.indices], A[part.normals]), 3));
      geometry.setIndex(new BufferAttribute(A[part.indices], 1));
      const field = part.field !== undefined && part.field !== null ? part.field : null;
      const values = field !== null ? A[part.values] : null;
      if (field !== null) {
        const f = this.fields[field];
        geometry.setAttribute('color', new BufferAttribute(mapValues(values, f.lut, f.range), 3));
        item.fieldsUsed.add(field);
      }
      if (cut) geometry.setAttribute('bsolidParam', new BufferAttribute(paramsVec3(params, ndir), 3));
      const material = meshMaterial({ color, opacity, vertexColors: field !== null, flat: !hasNormals, lighting: this.lighting, cut });
      const object = new Mesh(geometry, material);
      object.userData.pick = params ? { item: item.index, params, ndir, values, field, positions, cut } : null;
      return { object, material, base };
    }
    if (part.kind === 'lines') {
      const geometry = new LineSegmentsGeometry();
      geometry.setPositions(positions);
      const colors = part.colors !== undefined && part.colors !== null ? A[part.colors] : null;
      if (colors) geometry.setColors(linearColors(colors));
      if (cut) {
        const buffer = new InstancedInterleavedBuffer(paramsVec3(params, ndir), 6, 1);
        geometry.setAttribute('instanceParamStart', new InterleavedBufferAttribute(buffer, 3, 0));
        geometry.setAttribute('instanceParamEnd', new InterleavedBufferAttribute(buffer, 3, 3));
      }
      const width = Number.isFinite(part.width) && part.width > 0 ? part.width : 1;
      const material = lineMaterial({ color, width, opacity, vertexColors: !!colors, resolution: this.ctx.resolution, cut });
      const object = new LineSegments2(geometry, material);
      return { object, material, base };
    }
    if (part.kind === 'points') {
      const geometry = new BufferGeometry();
      geometry.setAttribute('position', new BufferAttribute(positions, 3));
      const size = Number.isFinite(part.size) && part.size > 0 ? part.size : 6;
      const material = pointsMaterial({ color, size, pixelRatio: this.ctx.pixelRatio, opacity });
      return { object: new Points(geometry, material), material, base };
    }
    return null;
  }

  /** A part's opacity: its own, times the item's slider relative to the item's initial opacity. */
  #opacity(base, item) {
    const factor = item.opacity0 > 0 ? item.opacity / item.opacity0 : item.opacity;
    return clamp01(base * factor);
  }

  item(index) {
    const item = this.items[index];
    if (!item) throw new Error(`no item ${index} (the scene has ${this.items.length})`);
    return item;
  }

  setOpacity(index, a) {
    const item = this.item(index);
    item.opacity = clamp01(Number(a));
    for (const p of item.parts) setOpacity(p.material, this.#opacity(p.base, item));
    for (const cap of item.caps) if (cap) setOpacity(cap.material, item.opacity);
  }

  setVisible(index, visible) {
    const item = this.item(index);
    item.visible = !!visible;
    item.group.visible = item.visible;
  }

  /** Cuts a solid item at param[d] = c (c at the upper end: no cut), with its cap. */
  setCut(index, d, c) {
    const item = this.item(index);
    if (!item.volume) throw new Error(`item ${index} (${item.name}) has no volume to cut`);
    const [lo, hi] = item.ranges[d];
    item.cuts[d] = Math.min(hi, Math.max(lo, Number(c)));
    item.cut.value.fromArray(cutVector(item.cuts, item.ranges));
    for (let k = 0; k < 3; k++) {
      this.#updateCap(item, k);
    }
  }

  #updateCap(item, d) {
    const c = item.cuts[d];
    const old = item.caps[d];
    if (!(c < item.ranges[d][1])) {
      if (old) {
        for (const object of old.objects) {
          item.group.remove(object);
          object.geometry.dispose();
        }
        old.material.dispose();
        item.caps[d] = null;
      }
      return;
    }
    const vals = cutVector(item.cuts, item.ranges);
    vals[d] = NO_CUT; // a cap is cut by the other directions only
    if (old && old.c === c) {
      old.uniform.value.fromArray(vals);
      return;
    }
    const vol = item.volume;
    const cap = old || (() => {
      const uniform = cutUniform();
      const material = meshMaterial({
        color: vol.color, opacity: item.opacity, vertexColors: vol.field !== null && !!vol.values, flat: false, lighting: this.lighting, cut: uniform,
      });
      // The cap at c, and for a closed direction the seam at its start, which the cut opens too.
      const objects = (vol.closed[d] ? [0, 1] : [0]).map(() => new Mesh(new BufferGeometry(), material));
      item.group.add(...objects);
      return { objects, material, uniform, c };
    })();
    const at = [c, item.ranges[d][0]];
    cap.objects.forEach((object, k) => {
      const mesh = capMesh(vol, d, at[k]);
      object.geometry.dispose();
      object.geometry = this.#capGeometry(mesh, vol.field);
      object.userData.pick = { item: item.index, params: mesh.params, ndir: 3, values: mesh.values, field: vol.field, positions: mesh.positions, cut: cap.uniform };
    });
    cap.c = c;
    cap.uniform.value.fromArray(vals);
    item.caps[d] = cap;
  }

  #capGeometry(mesh, field) {
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new BufferAttribute(mesh.positions, 3));
    geometry.setAttribute('normal', new BufferAttribute(mesh.normals, 3));
    geometry.setAttribute('bsolidParam', new BufferAttribute(mesh.params, 3));
    geometry.setIndex(new BufferAttribute(mesh.indices, 1));
    if (field !== null && mesh.values) {
      const f = this.fields[field];
      geometry.setAttribute('color', new BufferAttribute(mapValues(mesh.values, f.lut, f.range), 3));
    }
    return geometry;
  }

  /** The meshes that picking may hit (visible items' meshes with params, and the caps). */
  pickables() {
    const out = [];
    for (const item of this.items) {
      if (!item.visible) continue;
      for (const p of item.parts) if (p.object.isMesh && p.object.userData.pick && p.material.opacity > 0) out.push(p.object);
      for (const cap of item.caps) if (cap && cap.material.opacity > 0) out.push(...cap.objects);
    }
    return out;
  }

  /** The fields that a visible item shows (for the colour bars), in order. */
  fieldsShown() {
    const shown = new Set();
    for (const item of this.items) if (item.visible) for (const f of item.fieldsUsed) shown.add(f);
    return [...shown].sort((a, b) => a - b);
  }

  dispose() {
    this.group.traverse((o) => {
      if (o.geometry) o.geometry.dispose();
      if (o.material) o.material.dispose();
    });
    this.group.clear();
  }
}
