import { test } from 'node:test';
import assert from 'node:assert/strict';

test('the entry module: named exports, the anywidget default export, the global', async () => {
  const mod = await import('../src/index.js');
  assert.equal(typeof mod.decode, 'function');
  assert.equal(typeof mod.decodeSync, 'function');
  assert.equal(typeof mod.mount, 'function');
  assert.equal(typeof mod.default.render, 'function');
  assert.equal(globalThis.bsolidViewer.mount, mod.mount);
  assert.equal(globalThis.bsolidViewer.decode, mod.decode);
});
