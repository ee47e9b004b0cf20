// bsolid's browser front-end: decode BSV1 scenes and draw them.
// One module, three hosts: a standalone page, a self-contained HTML file
// (globalThis.bsolidViewer), and the notebook widget (the default export,
// anywidget's render).
import { decode, decodeSync } from './format.js';
import { mount, View } from './view.js';

export { decode, decodeSync, mount, View };

/** The host object of an anywidget model: its bytes, send and custom messages. */
function widgetHost(model) {
  return {
    data: model.get('_data'),
    send: (msg, buffers) => model.send(msg, undefined, buffers),
    on: (type, cb) => {
      const handler = (msg, buffers) => {
        if (msg && msg.type === type) cb(msg, buffers);
      };
      model.on('msg:custom', handler);
      return () => model.off('msg:custom', handler);
    },
  };
}

export default {
  async render({ model, el }) {
    let view = null;
    let alive = true;
    const start = async () => {
      el.replaceChildren();
      try {
        view = await mount(el, widgetHost(model));
        if (!alive) view.dispose();
      } catch {
        view = null; // mount has shown the error in el
      }
    };
    const onData = () => {
      if (view) view.update(model.get('_data')).catch(() => {}); // shown in el
      else start();
    };
    model.on('change:_data', onData);
    await start();
    return () => {
      alive = false;
      model.off('change:_data', onData);
      if (view) view.dispose();
      view = null;
    };
  },
};

globalThis.bsolidViewer = { mount, decode };
