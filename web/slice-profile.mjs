// Profiles the diagnostics of a large tree checked in slices in the browser: headless Chromium
// opens the studio served at URL with `?generated=NODES`, waits for the first check (which also
// runs the analysis code for the first time, so V8 compiles it then), then records a performance
// trace while the tree is edited twice (the root's first child moved right, then back) and
// checked again after each edit. Each slice leaves a mark at its start and end in the trace
// (studio/src/diagnostics.rs, `SLICE_STARTS`); the marks carry the main thread's CPU clock, so
// the report gives each slice's CPU time apart from its wall time — on a loaded machine the
// thread also waits for a core (here the GPU process renders with SwiftShader on the same two
// cores). Slices over 4 ms of CPU are listed with what else ran on the thread meanwhile.
//
// Not a test (it asserts nothing): a measurement anyone can rerun.
//   node web/slice-profile.mjs URL [NODES] [TRACE.json]     defaults: 10000 nodes, a temporary trace
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { launchChromium, moveFirstChildOfRootRight } from './chromium.mjs';

const [url, nodesArg = '10000', tracePath = path.join(fs.mkdtempSync(path.join(os.tmpdir(), 'umbra-trace-')), 'trace.json')] =
  process.argv.slice(2);
if (!url || !/^[1-9][0-9]*$/.test(nodesArg)) {
  console.error('usage: node web/slice-profile.mjs URL [NODES] [TRACE.json]');
  process.exit(2);
}
const SLICE_STARTS = 'umbra: diagnostics slice starts';
const SLICE_ENDS = 'umbra: diagnostics slice ends';

const browser = await launchChromium();
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
  const summaries = [];
  page.on('console', (message) => {
    if (message.text().startsWith('diagnostics: checked')) summaries.push(message.text());
  });
  const waitForSummaries = async (count) => {
    const deadline = Date.now() + 180_000;
    while (summaries.length < count && Date.now() < deadline) await page.waitForTimeout(100);
    if (summaries.length < count) throw new Error(`no diagnostics summary ${count} within 180 s`);
  };
  const pageUrl = new URL(url);
  pageUrl.searchParams.set('generated', nodesArg);
  await page.goto(pageUrl.href, { waitUntil: 'load', timeout: 120_000 });
  await waitForSummaries(1);
  await browser.startTracing(page, { path: tracePath, categories: ['devtools.timeline', 'v8', 'v8.wasm', 'disabled-by-default-v8.gc', 'toplevel'] });
  await moveFirstChildOfRootRight(page);
  await waitForSummaries(2);
  await page.keyboard.press('Alt+ArrowLeft');
  await waitForSummaries(3);
  await browser.stopTracing();
  for (const summary of summaries) console.log(summary);
} finally {
  await browser.close();
}

const trace = JSON.parse(fs.readFileSync(tracePath, 'utf8'));
const events = Array.isArray(trace) ? trace : trace.traceEvents;
const label = (event) => event.args?.data?.message;
const marks = events.filter((event) => event.name === 'TimeStamp' && [SLICE_STARTS, SLICE_ENDS].includes(label(event)));
marks.sort((a, b) => a.ts - b.ts);
const slices = [];
for (let index = 0; index + 1 < marks.length; index++) {
  const [start, end] = [marks[index], marks[index + 1]];
  if (label(start) !== SLICE_STARTS || label(end) !== SLICE_ENDS) continue;
  slices.push({ start, end, wallMs: (end.ts - start.ts) / 1000, cpuMs: (end.tts - start.tts) / 1000 });
}
if (slices.length === 0) {
  console.error(`no slice marks in the trace ${tracePath}`);
  process.exit(1);
}
const quantile = (values, q) => values.toSorted((a, b) => a - b)[Math.min(values.length - 1, Math.floor(values.length * q))];
const figures = (key) => {
  const values = slices.map((slice) => slice[key]);
  return `median ${quantile(values, 0.5).toFixed(2)}, 90th percentile ${quantile(values, 0.9).toFixed(2)}, longest ${quantile(values, 1).toFixed(2)} ms; ${values.filter((value) => value > 4).length} over 4 ms`;
};
console.log(`${slices.length} slices after the edits (trace: ${tracePath})`);
console.log(`  main-thread CPU: ${figures('cpuMs')}`);
console.log(`  wall clock:      ${figures('wallMs')}`);
for (const slice of slices.filter((s) => s.cpuMs > 4)) {
  const during = new Map();
  for (const event of events) {
    if (event.ph !== 'X' || event.tid !== slice.start.tid || event.pid !== slice.start.pid) continue;
    if (event.ts < slice.start.ts || event.ts > slice.end.ts) continue;
    const [count, cpu] = during.get(event.name) ?? [0, 0];
    during.set(event.name, [count + 1, cpu + (event.tdur ?? 0) / 1000]);
  }
  const meanwhile = [...during].map(([name, [count, cpu]]) => `${name} ×${count} (${cpu.toFixed(2)} ms)`).join(', ');
  console.log(`  slice of ${slice.cpuMs.toFixed(2)} ms CPU (${slice.wallMs.toFixed(2)} ms wall): ${meanwhile || 'nothing else traced'}`);
}
