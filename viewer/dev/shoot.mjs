// A tiny headless-Chromium driver for the dev checks (no dependencies):
// opens a page, prints its console messages and exceptions, waits for
// el.dataset.bsolidReady (or bsolidError), runs optional steps and saves a
// screenshot.
//   node --experimental-websocket dev/shoot.mjs URL OUT.png [step ...]
// steps: eval:JS   click:X,Y[,shift]   drag:X0,Y0,X1,Y1   key:K[,ctrl[+shift]]   wait:MS
import { spawn } from 'node:child_process';
import { writeFileSync, mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

const [url, out, ...steps] = process.argv.slice(2);
const port = 9300 + Math.floor(Math.random() * 500);
const chrome = spawn(process.env.CHROMIUM || '/usr/bin/chromium', [
  '--headless', '--no-sandbox', '--disable-gpu', '--enable-unsafe-swiftshader', '--use-gl=angle', '--use-angle=swiftshader',
  '--allow-file-access-from-files', '--window-size=900,700', `--remote-debugging-port=${port}`,
  `--user-data-dir=${mkdtempSync(join(tmpdir(), 'bsv-'))}`, 'about:blank',
], { stdio: 'ignore' });
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
let failed = false;
try {
  let target;
  for (let k = 0; k < 50 && !target; k++) {
    await sleep(200);
    try {
      target = (await (await fetch(`http://127.0.0.1:${port}/json`)).json()).find((t) => t.type === 'page');
    } catch { /* not up yet */ }
  }
  const ws = new WebSocket(target.webSocketDebuggerUrl);
  await new Promise((r) => ws.addEventListener('open', r));
  let id = 0;
  const waiting = new Map();
  ws.addEventListener('message', (ev) => {
    const msg = JSON.parse(ev.data);
    if (msg.id && waiting.has(msg.id)) {
      waiting.get(msg.id)(msg);
      waiting.delete(msg.id);
    } else if (msg.method === 'Runtime.consoleAPICalled') {
      const text = msg.params.args.map((a) => a.value ?? a.description ?? a.type).join(' ');
      console.log(`console.${msg.params.type}: ${text}`);
      if (msg.params.type === 'error' || msg.params.type === 'warning') failed = true;
    } else if (msg.method === 'Runtime.exceptionThrown') {
      console.log(`exception: ${msg.params.exceptionDetails.exception?.description ?? msg.params.exceptionDetails.text}`);
      failed = true;
    } else if (msg.method === 'Log.entryAdded') {
      console.log(`log.${msg.params.entry.level}: ${msg.params.entry.text}`);
    }
  });
  const send = (method, params = {}) => new Promise((r) => {
    waiting.set(++id, r);
    ws.send(JSON.stringify({ id, method, params }));
  });
  const evaluate = async (expression) => (await send('Runtime.evaluate', { expression, awaitPromise: true, returnByValue: true })).result?.result?.value;
  await send('Runtime.enable');
  await send('Log.enable');
  await send('Page.enable');
  await send('Page.navigate', { url });
  let state;
  for (let k = 0; k < 100; k++) {
    await sleep(100);
    state = await evaluate(`(() => { const e = document.querySelector('[data-bsolid-ready], [data-bsolid-error]'); return e ? JSON.stringify({ready: e.dataset.bsolidReady, error: e.dataset.bsolidError}) : null })()`);
    if (state) break;
  }
  console.log(`state: ${state}`);
  const mouse = (type, x, y, modifiers = 0) => send('Input.dispatchMouseEvent', { type, x, y, modifiers, button: 'left', buttons: type === 'mouseReleased' ? 0 : 1, clickCount: 1 });
  for (const step of steps) {
    const [kind, arg] = [step.slice(0, step.indexOf(':')), step.slice(step.indexOf(':') + 1)];
    if (kind === 'eval') console.log(`eval ${arg} -> ${JSON.stringify(await evaluate(arg))}`);
    else if (kind === 'wait') await sleep(Number(arg));
    else if (kind === 'click') {
      // click:X,Y or click:X,Y,shift (a shift-click)
      const [x, y, mod] = arg.split(',');
      const modifiers = mod === 'shift' ? 8 : 0;
      await send('Input.dispatchMouseEvent', { type: 'mouseMoved', x: Number(x), y: Number(y), modifiers });
      await mouse('mousePressed', Number(x), Number(y), modifiers);
      await mouse('mouseReleased', Number(x), Number(y), modifiers);
    } else if (kind === 'key') {
      // key:z,ctrl or key:z,ctrl+shift (to the focused element)
      const [key, mods = ''] = arg.split(',');
      const modifiers = (mods.includes('ctrl') ? 2 : 0) | (mods.includes('shift') ? 8 : 0);
      const code = `Key${key.toUpperCase()}`;
      const vk = key.toUpperCase().charCodeAt(0);
      await send('Input.dispatchKeyEvent', { type: 'rawKeyDown', key, code, windowsVirtualKeyCode: vk, modifiers });
      await send('Input.dispatchKeyEvent', { type: 'keyUp', key, code, windowsVirtualKeyCode: vk, modifiers });
    } else if (kind === 'drag') {
      const [x0, y0, x1, y1] = arg.split(',').map(Number);
      await mouse('mousePressed', x0, y0);
      for (let s = 1; s <= 10; s++) {
        await send('Input.dispatchMouseEvent', { type: 'mouseMoved', x: x0 + ((x1 - x0) * s) / 10, y: y0 + ((y1 - y0) * s) / 10, button: 'left', buttons: 1 });
      }
      await mouse('mouseReleased', x1, y1);
    }
  }
  await sleep(300);
  // CLIP=x,y,w,h,scale: a magnified part of the page.
  const clip = process.env.CLIP ? Object.fromEntries(['x', 'y', 'width', 'height', 'scale'].map((k, i) => [k, Number(process.env.CLIP.split(',')[i])])) : undefined;
  const shot = await send('Page.captureScreenshot', { format: 'png', ...(clip && { clip }) });
  writeFileSync(out, Buffer.from(shot.result.data, 'base64'));
  console.log(`wrote ${out}`);
  ws.close();
} finally {
  chrome.kill();
}
process.exitCode = failed ? 1 : 0;
