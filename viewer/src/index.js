// bsolid's browser front-end: decode BSV1 scenes and draw them.
// One module, three hosts: a standalone page, a self-contained HTML file
// (globalThis.bsolidViewer), and the notebook widget (the default export,
// anywidget's render). Editing (docs/edit-protocol.md): edit(el, host) with
// websocketHost (bsolid edit's page) or anywidgetHost (the widget).
import { decode, decodeSync } from './format.js';
import { mount, View } from './view.js';
import { startEditor } from './editor.js';
import { anywidgetHost, websocketHost } from './hosts.js';

/** Mounts an editing view of host's geometry in el (sends hello): Promise<View>. */
export const edit = (el, host, options) => startEditor(el, host, mount, options);

export { decode, decodeSync, mount, View, anywidgetHost, websocketHost };

/** The host object of an anywidget model (view only): its bytes, send and custom messages. */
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

/** The editing widget: geometry in custom messages, edits sent to the kernel. */
async function renderEdit(model, el) {
  el.replaceChildren();
  const host = anywidgetHost(model);
  let view = null;
  let alive = true;
  try {
    // A notebook's title and tab are JupyterLab's: no "* " and no leave warning (the kernel keeps the model).
    view = await edit(el, host, { title: false, beforeunload: false });
    el.bsolidView = view; // for scripts and tests in the page, as bsolid edit's page has globalThis.bsolidView
    if (!alive) view.dispose();
  } catch {
    view = null; // shown in el
  }
  return () => {
    alive = false;
    host.close();
    if (view) view.dispose();
    view = null;
  };
}

export default {
  async render({ model, el }) {
    if (model.get('_edit')) return renderEdit(model, el);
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

globalThis.bsolidViewer = { mount, decode, edit, websocketHost, anywidgetHost };
