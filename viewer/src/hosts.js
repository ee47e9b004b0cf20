// The hosts of the editor (docs/edit-protocol.md): the page never knows where
// it runs. A host is {data, send, on}: data a Promise of the first geometry
// (BSV1 bytes), send(msg) one JSON message to the model's keeper,
// on(type, cb) for "geometry" (cb(bytes, seq), every geometry including the
// first), "state", "error", "saved" (cb(msg)); on returns an unsubscribe.

/** A small event hub with a first-geometry Promise, shared by the hosts. */
function hub() {
  const listeners = new Map();
  let resolveFirst;
  let rejectFirst;
  let first = true;
  const data = new Promise((res, rej) => {
    resolveFirst = res;
    rejectFirst = rej;
  });
  data.catch(() => {}); // a host that failed before anyone waited: not an unhandled rejection
  const emit = (type, ...args) => {
    if (type === 'geometry' && first) {
      first = false;
      resolveFirst(args[0]);
    }
    for (const cb of [...(listeners.get(type) || [])]) {
      try {
        cb(...args);
      } catch (e) {
        console.error(`bsolid editor: a "${type}" handler failed:`, e);
      }
    }
  };
  const on = (type, cb) => {
    if (!listeners.has(type)) listeners.set(type, new Set());
    listeners.get(type).add(cb);
    return () => listeners.get(type).delete(cb);
  };
  const fail = (message) => {
    if (first) {
      first = false;
      rejectFirst(new Error(message));
    }
    emit('error', { type: 'error', seq: null, message });
  };
  return { data, emit, on, fail };
}

/**
 * A binary WebSocket frame: 4 bytes of seq (uint32, little-endian), then the
 * BSV1 blob. Returns {seq, bytes} (bytes a view, no copy).
 */
export function parseGeometryFrame(frame) {
  const u8 = frame instanceof Uint8Array ? frame : ArrayBuffer.isView(frame)
    ? new Uint8Array(frame.buffer, frame.byteOffset, frame.byteLength) : new Uint8Array(frame);
  if (u8.length < 4) throw new Error(`a geometry frame of ${u8.length} bytes (it needs 4 of seq and a blob)`);
  const seq = new DataView(u8.buffer, u8.byteOffset, 4).getUint32(0, true);
  return { seq, bytes: u8.subarray(4) };
}

/** A JSON text message of the host: the object, or an error message object. */
export function parseTextMessage(text) {
  let msg;
  try {
    msg = JSON.parse(text);
  } catch (e) {
    return { type: 'error', seq: null, message: `the server sent a message that is not JSON (${e.message})` };
  }
  if (msg === null || typeof msg !== 'object' || typeof msg.type !== 'string') {
    return { type: 'error', seq: null, message: 'the server sent a message without a type' };
  }
  return msg;
}

/** The WebSocket URL of a page: its own URL (without query and fragment) with "ws" appended. */
export function websocketURL(pageURL) {
  const u = new URL(pageURL);
  if (u.protocol === 'ws:' || u.protocol === 'wss:') return u.href;
  u.protocol = u.protocol === 'https:' ? 'wss:' : 'ws:';
  u.search = '';
  u.hash = '';
  u.pathname = u.pathname.endsWith('/') ? `${u.pathname}ws` : `${u.pathname}/ws`;
  return u.href;
}

/**
 * The host of `bsolid edit`'s page: a WebSocket at the page's URL + "ws"
 * (or a ws:// URL itself). Messages sent before it opens wait for it; a
 * closed socket is an error shown in the page. `WebSocketClass` for tests.
 */
export function websocketHost(url = globalThis.location?.href, { WebSocketClass = globalThis.WebSocket } = {}) {
  const h = hub();
  const ws = new WebSocketClass(websocketURL(url));
  ws.binaryType = 'arraybuffer';
  const queue = [];
  let open = false;
  let closed = false;
  ws.addEventListener('open', () => {
    open = true;
    for (const text of queue.splice(0)) ws.send(text);
  });
  ws.addEventListener('message', (ev) => {
    if (typeof ev.data === 'string') {
      const msg = parseTextMessage(ev.data);
      h.emit(msg.type, msg);
      return;
    }
    let frame;
    try {
      frame = parseGeometryFrame(ev.data);
    } catch (e) {
      h.emit('error', { type: 'error', seq: null, message: e.message });
      return;
    }
    h.emit('geometry', frame.bytes, frame.seq);
  });
  const lost = (why) => {
    if (closed) return;
    closed = true;
    h.fail(`the connection to the server is closed${why}: edits are no longer sent (restart bsolid edit and reload the page)`);
  };
  ws.addEventListener('close', (ev) => lost(ev && ev.code && ev.code !== 1000 ? ` (code ${ev.code}${ev.reason ? `: ${ev.reason}` : ''})` : ''));
  ws.addEventListener('error', () => lost(''));
  return {
    data: h.data,
    on: h.on,
    send(msg) {
      const text = JSON.stringify(msg);
      if (closed) return false;
      if (open) ws.send(text);
      else queue.push(text);
      return true;
    },
    close: () => ws.close(),
    socket: ws,
  };
}

/**
 * The host of the notebook widget (anywidget): model.send(msg) to the
 * kernel; custom messages from it, a geometry {type: "geometry", seq} with
 * the blob in buffers[0].
 */
export function anywidgetHost(model) {
  const h = hub();
  const handler = (msg, buffers) => {
    if (!msg || typeof msg !== 'object' || typeof msg.type !== 'string') return;
    if (msg.type === 'geometry') {
      const b = buffers && buffers[0];
      if (!b) {
        h.emit('error', { type: 'error', seq: msg.seq ?? null, message: 'a geometry message without its blob' });
        return;
      }
      const bytes = b instanceof ArrayBuffer ? new Uint8Array(b) : new Uint8Array(b.buffer, b.byteOffset, b.byteLength);
      h.emit('geometry', bytes, msg.seq);
    } else {
      h.emit(msg.type, msg);
    }
  };
  model.on('msg:custom', handler);
  return {
    data: h.data,
    on: h.on,
    send(msg) {
      model.send(msg);
      return true;
    },
    close: () => model.off('msg:custom', handler),
  };
}
