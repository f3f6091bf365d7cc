// End to end through `umbra serve`, in headless Chromium (Debian's, driven by playwright-core):
// the studio served by it signs in from the session and opens with its example tree (checked,
// no diagnostics); Alt+P publishes it to the store (the dialog's name field has the focus, Enter
// publishes); the page is reloaded as a link that opens it from the store in the conveyor cell
// (`?cell=conveyor&open=org/name@version`); Alt+R runs it in rerun, and rerun's web viewer opens
// in a new tab, connected to the run's gRPC server. The test fails on any console error of the
// studio, and on any of the viewer except the ones it makes offline (rerun's viewer fetches
// fonts, telemetry and its examples manifest from the internet: `net::ERR_NAME_NOT_RESOLVED`
// and the `TypeError: Failed to fetch` thrown in its `re_viewer.js` for those — nothing else).
// Through the server it then checks the run (its tree version, the entities it logged), writes
// the run's `.rrd` for `rerun rrd verify`, publishes the recording and finds it by provenance.
// It then looks for the seeded forging library in the palette's store section, and learns a
// library from the seeded forging demonstrations in the studio's web worker (dropped on the page
// as CSV files, Ctrl+Enter). Last, a `?attach=host:port` link watches a BehaviorTree.CPP 4.8.2
// process (behaviortreepy's Groot2Publisher, started here) live: the studio receives as many
// transitions as the process logs itself, and reports the process's end. Screenshots of the
// studio and the viewer go to SHOTS_DIR.
//
// Usage: node web/serve-e2e.mjs BASE_URL TOKEN SHOTS_DIR
import { spawn } from 'node:child_process';
import { readFileSync, writeFileSync } from 'node:fs';
import { createInterface } from 'node:readline';
import { launchChromium } from './chromium.mjs';

const [base, token, shots] = process.argv.slice(2);
if (!base || !token || !shots) {
  console.error('usage: node web/serve-e2e.mjs BASE_URL TOKEN SHOTS_DIR');
  process.exit(2);
}

const problems = [];
const fail = (message) => {
  problems.push(message);
};
const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

async function api(method, path, body) {
  const response = await fetch(base + path, {
    method,
    headers: { Authorization: `Bearer ${token}`, ...(body ? { 'Content-Type': 'application/json' } : {}) },
    body: body ? JSON.stringify(body) : undefined,
  });
  const bytes = Buffer.from(await response.arrayBuffer());
  return { status: response.status, bytes, json: () => JSON.parse(bytes.toString('utf8')) };
}

/// Polls `check` (async, returns a value or undefined) until it answers or `ms` pass.
async function waitFor(what, ms, check) {
  const deadline = Date.now() + ms;
  for (;;) {
    const value = await check();
    if (value !== undefined && value !== false) return value;
    if (Date.now() > deadline) throw new Error(`timed out after ${ms} ms waiting for ${what}`);
    await sleep(250);
  }
}

const browser = await launchChromium();
const context = await browser.newContext({ viewport: { width: 1400, height: 860 } });

function watch(page, label, allowed = () => false) {
  page.on('console', (message) => {
    if (message.type() === 'error' && !allowed(message.text())) fail(`console error (${label}): ${message.text()}`);
  });
  page.on('pageerror', (error) => {
    if (!allowed(String(error.message) + String(error.stack))) fail(`page error (${label}): ${error.message}`);
  });
  page.on('crash', () => fail(`the page crashed (${label})`));
}

async function studioLoaded(page) {
  await page.waitForFunction(() => !document.getElementById('umbra_loading'), null, { timeout: 120_000 });
  await page.waitForTimeout(3_000);
}

// What the viewer may log offline, by pattern: failed loads of unresolvable internet names, and
// the fetch errors its wasm reports for them.
const offline = (text) => /net::ERR_NAME_NOT_RESOLVED/.test(text) || (/TypeError: Failed to fetch/.test(text) && /re_viewer\.js/.test(text));

try {
  const page = await context.newPage();
  watch(page, 'studio');
  await page.goto(base + '/', { waitUntil: 'load', timeout: 120_000 });
  await studioLoaded(page);
  await page.screenshot({ path: `${shots}/studio.png` });

  // Publish the example tree (the dialog's name field has the focus; Enter publishes).
  await page.mouse.click(700, 650);
  await page.keyboard.press('Alt+KeyP');
  await page.waitForTimeout(1_000);
  await page.screenshot({ path: `${shots}/studio-publish.png` });
  await page.keyboard.press('Enter');
  const artifact = 'local/pick_and_place_reactive';
  await waitFor(`${artifact}@1.0.0 in the store`, 30_000, async () => (await api('GET', `/api/artifacts/${artifact}/versions/1.0.0`)).status === 200);
  console.log(`published ${artifact}@1.0.0 from the studio`);

  // A link that opens it from the store, in the conveyor cell.
  await page.goto(`${base}/?cell=conveyor&open=${encodeURIComponent(`${artifact}@1.0.0`)}`, { waitUntil: 'load', timeout: 120_000 });
  await studioLoaded(page);
  await waitFor('the studio pulling the tree', 30_000, async () => {
    const log = (await api('GET', `/api/artifacts/${artifact}/log`)).json();
    return log.entries?.some((entry) => entry.version === '1.0.0');
  });
  await page.screenshot({ path: `${shots}/studio-opened.png` });

  // What rerun's started viewer looks like without a run: its welcome page, here with the error of
  // a data source nothing answers at (port 9). The run's frames are measured against its
  // screenshots' size (PNG bytes grow with what is drawn: ~80 KB idle, ~220 KB with the run).
  const idle = await context.newPage();
  await idle.goto(`${base}/viewer/?url=${encodeURIComponent('rerun+http://127.0.0.1:9/proxy')}`, { waitUntil: 'load', timeout: 120_000 });
  await idle.waitForFunction(() => document.getElementById('center_text')?.classList.contains('hidden'), null, { timeout: 120_000 });
  await idle.waitForTimeout(2_000);
  const idleBytes = Math.max((await idle.screenshot({ timeout: 120_000 })).length, (await idle.screenshot({ timeout: 120_000 })).length);
  await idle.close();

  // Run in rerun: the viewer opens in a new tab.
  await page.mouse.click(700, 650);
  const pressed = Date.now();
  const popupPromise = context.waitForEvent('page', { timeout: 30_000 });
  await page.keyboard.press('Alt+KeyR');
  const viewer = await popupPromise;
  watch(viewer, 'viewer', offline);
  await viewer.waitForLoadState('load', { timeout: 120_000 });
  const loadedMs = Date.now() - pressed;
  // The viewer's page hides its centre text once its wasm runs; the first frame with the run is
  // the first screenshot clearly larger than the idle viewer's.
  await viewer.waitForFunction(() => document.getElementById('center_text')?.classList.contains('hidden'), null, { timeout: 120_000 });
  const startedMs = Date.now() - pressed;
  // rerun's viewer keeps the page busy while it decodes a run: screenshots may wait for it.
  const shot = (options = {}) => viewer.screenshot({ timeout: 120_000, ...options });
  let framedMs;
  let largestBytes = 0;
  for (const deadline = Date.now() + 120_000; framedMs === undefined && Date.now() < deadline; ) {
    const bytes = (await shot()).length;
    largestBytes = Math.max(largestBytes, bytes);
    if (bytes > idleBytes * 1.3) framedMs = Date.now() - pressed;
    else await viewer.waitForTimeout(250);
  }
  await viewer.waitForTimeout(5_000);
  await shot({ path: `${shots}/viewer.png` });
  console.log(`Run in rerun → viewer page loaded ${loadedMs} ms, viewer started ${startedMs} ms, first frame with the run ${framedMs ?? 'not seen'} ms (screenshots: idle viewer ${idleBytes} bytes, largest ${largestBytes})`);
  if (framedMs === undefined) fail(`the viewer never showed the run (no screenshot in 120 s above 1.3 × the idle viewer's ${idleBytes} bytes)`);

  // The run, through the server.
  const run = (await api('GET', '/api/runs')).json()[0];
  if (run?.tree_version !== `${artifact}@1.0.0`) fail(`the run does not name the tree's store version: ${JSON.stringify(run)}`);
  const ended = await waitFor('the run to end', 300_000, async () => {
    const info = (await api('GET', `/api/runs/${run.id}`)).json();
    return info.state === 'running' ? undefined : info;
  });
  if (ended.state !== 'finished') fail(`the run ended ${ended.state}: ${ended.message}`);
  const entities = Object.keys((await api('GET', `/api/runs/${run.id}/entities`)).json().entities);
  for (const expected of ['/tree/graph', '/world/robot/tcp', '/log/events']) {
    if (!entities.includes(expected)) fail(`the recording has no ${expected}: ${entities.join(', ')}`);
  }
  if (!entities.some((path) => path.startsWith('/tree/status/'))) fail('the recording has no status lanes');
  const rrd = await api('GET', `/api/runs/${run.id}/recording.rrd`);
  writeFileSync(`${shots}/run.rrd`, rrd.bytes);
  console.log(`run ${run.id}: ${ended.ticks} ticks, ${entities.length} entities, ${rrd.bytes.length} bytes of .rrd`);

  // Publish the recording; it is found by what it was derived from.
  const published = await api('POST', `/api/runs/${run.id}/publish`, { artifact: 'local/conveyor-run@1.0.0' });
  if (published.status !== 201) fail(`publishing the recording: ${published.status} ${published.bytes}`);
  const found = (await api('GET', `/api/search?derived_from=${encodeURIComponent(`${artifact}@1.0.0`)}`)).json();
  if (!found.hits?.some((hit) => hit.artifact === 'local/conveyor-run')) fail(`search by provenance did not find the recording: ${JSON.stringify(found)}`);

  // The viewer is done with (its SwiftShader rendering would take the cores the learning needs).
  await viewer.close();

  // The palette's store section holds the seeded forging library.
  await page.mouse.click(700, 650);
  await page.keyboard.press('Control+KeyF');
  await page.keyboard.type('forging-library');
  await page.waitForTimeout(1_000);
  await page.screenshot({ path: `${shots}/studio-palette.png` });
  await page.keyboard.press('Escape');

  // Learning in the browser: the seeded forging demonstrations, dropped on the studio as CSV
  // files, join the learning dialog; Ctrl+Enter learns them in the web worker, and the studio
  // tells the result on the console.
  const demos = [];
  for (let n = 1; n <= 6; n++) {
    const path = `/api/artifacts/local/forging-demo-${n}/versions/1.0.0/pull`;
    const pulled = await waitFor(`forging-demo-${n} in the store`, 120_000, async () => {
      const response = await api('GET', path);
      return response.status === 200 ? response : undefined;
    });
    demos.push({ name: `forging-demo-${n}.csv`, text: pulled.bytes.toString('utf8') });
  }
  const learnedMessage = page.waitForEvent('console', { predicate: (message) => message.text().startsWith('Learned '), timeout: 300_000 });
  const dataTransfer = await page.evaluateHandle((files) => {
    const transfer = new DataTransfer();
    for (const file of files) transfer.items.add(new File([file.text], file.name, { type: 'text/csv' }));
    return transfer;
  }, demos);
  await page.dispatchEvent('#umbra_canvas', 'dragover', { dataTransfer });
  await page.dispatchEvent('#umbra_canvas', 'drop', { dataTransfer });
  await page.waitForTimeout(3_000);
  await page.mouse.click(1300, 700);
  const learnPressed = Date.now();
  await page.keyboard.press('Control+Enter');
  // The page stays responsive while the worker learns: the longest wait for an animation frame
  // over two seconds of learning (frames take ~160 ms here with SwiftShader drawing the dialog;
  // learning on the page's thread would block it for the whole job, ~6 s).
  await page.waitForTimeout(300);
  const longestFrameMs = await page.evaluate(async () => {
    let longest = 0;
    const until = performance.now() + 2_000;
    while (performance.now() < until) {
      const before = performance.now();
      await new Promise((resolve) => requestAnimationFrame(resolve));
      longest = Math.max(longest, performance.now() - before);
    }
    return longest;
  });
  console.log(`longest wait for a frame while learning: ${Math.round(longestFrameMs)} ms`);
  if (longestFrameMs > 2_000) fail(`the page froze for ${Math.round(longestFrameMs)} ms while learning`);
  const learned = await learnedMessage;
  console.log(`learned in the browser's web worker in ${Date.now() - learnPressed} ms: ${learned.text()}`);
  await page.waitForTimeout(1_000);
  await page.screenshot({ path: `${shots}/studio-learned.png` });

  // Watching a running BT.CPP process: a link attaches, the ticks arrive, the end is reported.
  const robotPort = 21_000 + Math.floor(Math.random() * 20_000);
  const robotLog = `${shots}/robot.btlog`;
  const robot = spawn('python3', ['groot2/tests/btcpp_publisher.py', String(robotPort), robotLog], { stdio: ['pipe', 'pipe', 'inherit'] });
  const robotLines = createInterface({ input: robot.stdout });
  const robotSaid = (word) => new Promise((resolve, reject) => {
    robotLines.on('line', (line) => line.trim() === word && resolve());
    robot.on('exit', () => reject(new Error(`the BT.CPP process ended before '${word}'`)));
  });
  await robotSaid('ready');
  const watching = page.waitForEvent('console', { predicate: (message) => message.text().startsWith('Watching the tree of'), timeout: 120_000 });
  const attachStarted = Date.now();
  await page.goto(`${base}/?attach=${encodeURIComponent(`127.0.0.1:${robotPort}`)}`, { waitUntil: 'load', timeout: 120_000 });
  console.log(`${(await watching).text()} (${Date.now() - attachStarted} ms after the link was opened, page load included)`);
  const ticked = robotSaid('ticked');
  robot.stdin.write('tick 100 5\n');
  await ticked;
  await page.waitForTimeout(2_000);
  await page.screenshot({ path: `${shots}/studio-attached.png` });
  const lost = page.waitForEvent('console', { predicate: (message) => message.text().startsWith('Lost the running tree'), timeout: 60_000 });
  robot.stdin.write('quit\n');
  const lostText = (await lost).text();
  // The process's own log: magic (18), version (1), XML length (4), XML, start (8), 9 bytes per transition.
  const logged = readFileSync(robotLog);
  const logTransitions = (logged.length - 31 - logged.readInt32LE(19)) / 9;
  const received = Number(/\((\d+) transitions received\)/.exec(lostText)?.[1]);
  console.log(`attached: the studio received ${received} transitions, the process logged ${logTransitions}; ${lostText}`);
  if (received !== logTransitions) fail(`the studio received ${received} transitions; the process logged ${logTransitions}`);
} catch (error) {
  fail(`the flow broke off: ${error.stack ?? error}`);
} finally {
  await browser.close();
}

if (problems.length > 0) {
  console.error(problems.join('\n'));
  process.exit(1);
}
console.log(`serve end-to-end test passed; screenshots in ${shots}`);
