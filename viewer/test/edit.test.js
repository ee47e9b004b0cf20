// The editor's pure parts: hosts (frames, messages), the stale-reply rule,
// the once-per-frame throttle, the selection's indices.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { decodeSync } from '../src/format.js';
import { anywidgetHost, parseGeometryFrame, parseTextMessage, websocketHost, websocketURL } from '../src/hosts.js';
import {
  carrySelection, centroid, clickSelection, flatIndex, FrameThrottle, isFresh, layerIndices, nearestPoint, netIndex, parseNumber,
} from '../src/selection.js';
import { fakeHost, netBlob, sampleNet } from '../dev/fake-host.js';

const tick = () => new Promise((r) => setTimeout(r, 0));

function blobOf(shape = [2, 3, 4]) {
  return netBlob(sampleNet(shape));
}

/** A frame as the server sends it: uint32 LE seq, then the blob. */
function frame(seq, blob) {
  const out = new Uint8Array(4 + blob.length);
  new DataView(out.buffer).setUint32(0, seq, true);
  out.set(blob, 4);
  return out.buffer;
}

class FakeSocket extends EventTarget {
  static last = null;
  constructor(url) {
    super();
    this.url = url;
    this.sent = [];
    FakeSocket.last = this;
  }
  send(text) { this.sent.push(text); }
  close() { this.fire('close', { code: 1000 }); }
  fire(type, props = {}) { this.dispatchEvent(Object.assign(new Event(type), props)); }
}

test('the WebSocket URL: the page URL + "ws"', () => {
  assert.equal(websocketURL('http://127.0.0.1:8123/TOKEN/'), 'ws://127.0.0.1:8123/TOKEN/ws');
  assert.equal(websocketURL('http://127.0.0.1:8123/TOKEN/?x=1#y'), 'ws://127.0.0.1:8123/TOKEN/ws');
  assert.equal(websocketURL('http://127.0.0.1:8123/TOKEN'), 'ws://127.0.0.1:8123/TOKEN/ws');
  assert.equal(websocketURL('https://h/T/'), 'wss://h/T/ws');
  assert.equal(websocketURL('ws://127.0.0.1:1/T/ws'), 'ws://127.0.0.1:1/T/ws');
});

test('a binary frame: 4 bytes of seq (little-endian), then a BSV1 blob with float64 points', () => {
  const net = sampleNet([2, 3, 4]);
  const blob = netBlob(net);
  const { seq, bytes } = parseGeometryFrame(frame(0x01020304, blob));
  assert.equal(seq, 0x01020304);
  assert.equal(bytes.length, blob.length);
  const { manifest, arrays } = decodeSync(bytes); // float64 at an address 4 mod 8: copied
  assert.deepEqual(manifest.edit.shape, [2, 3, 4]);
  assert.equal(arrays[manifest.edit.points].constructor, Float64Array);
  assert.deepEqual(Array.from(arrays[manifest.edit.points]), Array.from(net.points), 'the exact points');
  assert.deepEqual(Array.from(arrays[manifest.edit.weights]), Array.from(net.weights));
  assert.throws(() => parseGeometryFrame(new Uint8Array(3)), /3 bytes/);
  assert.equal(parseTextMessage('{"type": "state", "dirty": true}').dirty, true);
  assert.match(parseTextMessage('nope').message, /not JSON/);
  assert.match(parseTextMessage('[1]').message, /without a type/);
});

test('websocketHost: queues until open, decodes frames and text, a closed socket is an error', async () => {
  const host = websocketHost('http://127.0.0.1:9/T/', { WebSocketClass: FakeSocket });
  const ws = FakeSocket.last;
  assert.equal(ws.url, 'ws://127.0.0.1:9/T/ws');
  assert.equal(ws.binaryType, 'arraybuffer');
  const got = [];
  host.on('geometry', (bytes, seq) => got.push(['geometry', seq, bytes.length]));
  for (const type of ['state', 'error', 'saved']) host.on(type, (msg) => got.push([type, msg.seq]));
  host.send({ seq: 1, op: 'hello' });
  assert.deepEqual(ws.sent, [], 'not sent before open');
  ws.fire('open');
  assert.deepEqual(ws.sent.map((t) => JSON.parse(t)), [{ seq: 1, op: 'hello' }]);
  host.send({ seq: 2, op: 'move', indices: [[0, 0, 0]], by: [0.5, 0, 0], final: false });
  assert.deepEqual(JSON.parse(ws.sent[1]), { seq: 2, op: 'move', indices: [[0, 0, 0]], by: [0.5, 0, 0], final: false });
  const blob = blobOf();
  ws.fire('message', { data: '{"type": "state", "seq": 1, "dirty": false}' });
  ws.fire('message', { data: frame(1, blob) });
  ws.fire('message', { data: frame(2, blob) });
  ws.fire('message', { data: '{"type": "error", "seq": 3, "message": "weight -1 refused"}' });
  ws.fire('message', { data: '{"type": "saved", "seq": 4, "file": "a.json"}' });
  const first = await host.data;
  assert.equal(first.length, blob.length, 'data: the first geometry');
  assert.deepEqual(got, [['state', 1], ['geometry', 1, blob.length], ['geometry', 2, blob.length], ['error', 3], ['saved', 4]]);
  ws.fire('close', { code: 1006 });
  assert.deepEqual(got.at(-1), ['error', null]);
  assert.equal(host.send({ seq: 5, op: 'undo' }), false, 'nothing is sent on a closed socket');
  assert.equal(ws.sent.length, 2);
});

test('websocketHost: closed before the first geometry, data rejects with the reason', async () => {
  const host = websocketHost('http://127.0.0.1:9/T/', { WebSocketClass: FakeSocket });
  const errors = [];
  host.on('error', (m) => errors.push(m.message));
  FakeSocket.last.fire('error');
  await assert.rejects(host.data, /connection to the server is closed/);
  assert.equal(errors.length, 1);
});

test('anywidgetHost: model.send, custom messages, the geometry in buffers[0]', async () => {
  const handlers = [];
  const sent = [];
  const model = {
    send: (m) => sent.push(m),
    on: (name, cb) => { assert.equal(name, 'msg:custom'); handlers.push(cb); },
    off: (name, cb) => handlers.splice(handlers.indexOf(cb), 1),
  };
  const host = anywidgetHost(model);
  const got = [];
  host.on('geometry', (bytes, seq) => got.push(['geometry', seq, bytes.length, bytes.constructor.name]));
  host.on('state', (m) => got.push(['state', m.seq]));
  host.on('error', (m) => got.push(['error', m.message]));
  host.send({ seq: 1, op: 'hello' });
  assert.deepEqual(sent, [{ seq: 1, op: 'hello' }]);
  const blob = blobOf();
  const dv = new DataView(blob.buffer); // the widget gives DataViews
  handlers[0]({ type: 'state', seq: 1 }, []);
  handlers[0]({ type: 'geometry', seq: 1 }, [dv]);
  handlers[0]({ type: 'geometry', seq: 2 }, []);
  handlers[0](null, []);
  assert.equal((await host.data).length, blob.length);
  assert.deepEqual(got, [['state', 1], ['geometry', 1, blob.length, 'Uint8Array'], ['error', 'a geometry message without its blob']]);
  host.close();
  assert.equal(handlers.length, 0);
});

test('the stale-reply rule: only a seq above the last drawn one', () => {
  assert.equal(isFresh(1, null), true);
  assert.equal(isFresh(5, 4), true);
  assert.equal(isFresh(4, 4), false);
  assert.equal(isFresh(3, 4), false);
  assert.equal(isFresh(undefined, 4), false);
  // replies 2, 4, 3, 5 in that order: 3 is dropped
  let last = 1;
  const drawn = [];
  for (const s of [2, 4, 3, 5]) if (isFresh(s, last)) { last = s; drawn.push(s); }
  assert.deepEqual(drawn, [2, 4, 5]);
});

test('the throttle: at most one message per animation frame, the latest value, flush on release', () => {
  const frames = [];
  const raf = (cb) => frames.push(cb);
  const caf = (id) => { frames[id - 1] = null; };
  const sent = [];
  const t = new FrameThrottle((v) => sent.push(v), raf, caf);
  t.push(1); t.push(2); t.push(3); // three pointer moves in one frame
  assert.deepEqual(sent, []);
  assert.equal(frames.length, 1, 'one frame requested');
  frames[0]();
  assert.deepEqual(sent, [3]);
  frames[0](); // a frame without a new value sends nothing
  assert.deepEqual(sent, [3]);
  t.push(4);
  assert.equal(frames.length, 2);
  t.push(5);
  assert.equal(t.flush(), 5, 'the release takes the unsent value');
  assert.equal(frames[1], null, 'and cancels its frame');
  assert.equal(t.flush(), undefined);
  assert.deepEqual(sent, [3]);
  // many moves over many frames: one message per frame
  for (let f = 0; f < 10; f++) {
    for (let m = 0; m < 7; m++) t.push(f * 10 + m);
    frames.at(-1)();
  }
  assert.deepEqual(sent.slice(1), [6, 16, 26, 36, 46, 56, 66, 76, 86, 96]);
});

test('selection: flat index <-> (i, j, k), layers, clicks, clamping', () => {
  const shape = [3, 4, 5];
  for (let f = 0; f < 60; f++) assert.equal(flatIndex(netIndex(f, shape), shape), f);
  assert.equal(flatIndex([1, 2, 3], shape), (1 * 4 + 2) * 5 + 3);
  assert.deepEqual(netIndex(59, shape), [2, 3, 4]);
  const u1 = layerIndices(shape, 'u', 1);
  assert.equal(u1.length, 20);
  assert.ok(u1.every((f) => netIndex(f, shape)[0] === 1));
  assert.equal(layerIndices(shape, 'v', 3).length, 15);
  assert.deepEqual(layerIndices(shape, 2, 0).map((f) => netIndex(f, shape)[2]), Array(12).fill(0));
  assert.throws(() => layerIndices(shape, 'w', 5), /out of range \(0 \.\. 4\)/);
  assert.throws(() => layerIndices(shape, 'x', 0), /unknown direction/);
  // clicks
  assert.deepEqual(clickSelection([1, 2], 7, false), [7]);
  assert.deepEqual(clickSelection([1, 2], null, false), []);
  assert.deepEqual(clickSelection([1, 2], 0, true), [0, 1, 2]);
  assert.deepEqual(clickSelection([1, 2], 2, true), [1]);
  assert.deepEqual(clickSelection([1, 2], null, true), [1, 2]);
  // a new geometry of the same shape keeps the flat indices
  assert.deepEqual(carrySelection([3, 59], shape, [3, 4, 5]), [3, 59]);
  // another shape (an undo of a knot insertion): each (i, j, k) clamped, duplicates merged
  const f1 = flatIndex([2, 3, 4], shape);
  const f2 = flatIndex([2, 3, 3], shape);
  const f3 = flatIndex([0, 1, 1], shape);
  assert.deepEqual(carrySelection([f1, f2, f3], shape, [2, 4, 4]).map((f) => netIndex(f, [2, 4, 4])), [[0, 1, 1], [1, 3, 3]]);
  assert.deepEqual(carrySelection([f3], shape, [4, 4, 5]).map((f) => netIndex(f, [4, 4, 5])), [[0, 1, 1]]);
  // a knot insertion or degree elevation: cleared
  assert.deepEqual(carrySelection([f1], shape, [4, 4, 5], { clear: true }), []);
  assert.deepEqual(carrySelection([f1], shape, [3, 4, 5], { clear: true }), [f1], 'the same shape: kept');
});

test('nearest point on screen within the radius; centroid; typed numbers', () => {
  const screen = new Float64Array([10, 10, 50, 50, NaN, NaN, 53, 50]);
  assert.equal(nearestPoint(screen, 52, 50, 8), 3);
  assert.equal(nearestPoint(screen, 49, 51, 8), 1);
  assert.equal(nearestPoint(screen, 30, 30, 8), null);
  assert.equal(nearestPoint(screen, 10, 17, 8), 0);
  assert.equal(nearestPoint(screen, 10, 19, 8), null);
  assert.deepEqual(centroid(new Float64Array([0, 0, 0, 2, 4, 6, 9, 9, 9]), [0, 1]), [1, 2, 3]);
  assert.equal(parseNumber(' 0.1 '), 0.1);
  assert.equal(parseNumber('-1'), -1);
  assert.equal(parseNumber('1e-3'), 0.001);
  assert.equal(parseNumber('0.30000000000000004'), 0.30000000000000004, 'exact round trip');
  for (const bad of ['', 'abc', 'NaN', 'Infinity', '1,5']) assert.equal(parseNumber(bad), null, bad);
});

test('the dev page\'s fake host follows the protocol (drag, final, weight error, undo)', async () => {
  const host = fakeHost();
  const got = [];
  host.on('geometry', (bytes, seq) => got.push(['geometry', seq, decodeSync(bytes).manifest.edit.shape.join('x')]));
  host.on('state', (m) => got.push(['state', m.seq, m.dirty, m.can_undo]));
  host.on('error', (m) => got.push(['error', m.seq, m.message]));
  host.send({ seq: 1, op: 'hello' });
  await tick();
  const p0 = host.net.points.slice(0, 3);
  host.send({ seq: 2, op: 'move', indices: [[0, 0, 0]], by: [1, 0, 0], final: false });
  host.send({ seq: 3, op: 'move', indices: [[0, 0, 0]], by: [0.5, 0, 0], final: true });
  host.send({ seq: 4, op: 'weight', indices: [[0, 0, 0]], value: -1 });
  await tick();
  assert.equal(host.net.points[0], p0[0] + 0.5, 'moved from where the drag began');
  assert.equal(host.undo.length, 1, 'a drag is one undo step');
  host.send({ seq: 5, op: 'undo' });
  host.send({ seq: 6, op: 'insert_knot', direction: 'v', value: 0.25 });
  await tick();
  assert.deepEqual(Array.from(host.net.points.slice(0, 3)), [0, 0, 0]);
  assert.deepEqual(got.filter((g) => g[0] === 'geometry').map((g) => g.slice(1)), [[1, '4x3x3'], [2, '4x3x3'], [3, '4x3x3'], [5, '4x3x3'], [6, '4x4x3']]);
  assert.deepEqual(got.find((g) => g[0] === 'error'), ['error', 4, 'weight -1 refused: a weight must be finite and > 0']);
});
