// Smoke test of the web build: headless Chromium (Debian's, driven by playwright-core) loads the
// studio served from dist/ on 127.0.0.1, and the test fails on any console error, page error or
// panic, or if the canvas stays blank; then it opens `?cell=conveyor` and steps the tree in the
// simulated conveyor cell, again failing on any console error or panic; then it opens a
// generated 10,000-node tree and fails unless its diagnostics were checked in slices of about
// 4 ms per frame (median; none as long as 50 ms). Headless Chromium has no
// WebGPU here; the studio renders with WebGL 2 (glow) on SwiftShader.
//
// Usage: node web/smoke-test.mjs URL SCREENSHOT.png
import { launchChromium, moveFirstChildOfRootRight } from './chromium.mjs';

const [url, screenshotPath] = process.argv.slice(2);
if (!url || !screenshotPath) {
  console.error('usage: node web/smoke-test.mjs URL SCREENSHOT.png');
  process.exit(2);
}

const browser = await launchChromium();
const problems = [];

// Opens the studio at `pageUrl` in a new page, recording console errors, page errors and crashes
// (tagged with `label`), and waits until eframe has started; `listen` sees the page before it
// loads.
async function openStudio(pageUrl, label, listen = () => {}) {
  const tag = label ? ` (${label})` : '';
  const page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
  page.on('console', (message) => {
    if (message.type() === 'error') problems.push(`console error${tag}: ${message.text()}`);
  });
  page.on('pageerror', (error) => problems.push(`page error${tag}: ${error.message}`));
  page.on('crash', () => problems.push(`the page crashed${tag}`));
  listen(page);
  await page.goto(pageUrl, { waitUntil: 'load', timeout: 120_000 });
  // main.rs removes the loading message once eframe started (or replaces it with the error).
  await page.waitForFunction(() => !document.getElementById('umbra_loading'), null, { timeout: 120_000 }).catch(async () => {
    const text = await page.evaluate(() => document.getElementById('umbra_loading')?.innerText ?? '');
    problems.push(`the studio did not start within 120 s${tag}: ${text.trim()}`);
  });
  return page;
}

// Lets a few frames render, focuses the canvas and steps the run `ticks` times (F10).
async function stepRun(page, { settleMs, ticks, pauseMs }) {
  await page.waitForTimeout(settleMs);
  await page.mouse.click(700, 600);
  for (let tick = 0; tick < ticks; tick++) {
    await page.keyboard.press('F10');
    await page.waitForTimeout(pauseMs);
  }
  await page.waitForTimeout(1_000);
}

try {
  // Tick the example tree three times, so the executor and the status rendering run in the
  // browser too.
  const page = await openStudio(url, '');
  await stepRun(page, { settleMs: 3_000, ticks: 3, pauseMs: 300 });
  const screenshot = await page.screenshot({ path: screenshotPath });
  // Count pixels that differ from the page background, decoding the screenshot in the browser.
  const painted = await page.evaluate(async (base64) => {
    const image = new Image();
    image.src = `data:image/png;base64,${base64}`;
    await image.decode();
    const canvas = document.createElement('canvas');
    canvas.width = image.width;
    canvas.height = image.height;
    const context = canvas.getContext('2d');
    context.drawImage(image, 0, 0);
    const { data } = context.getImageData(0, 0, image.width, image.height);
    const [r0, g0, b0] = [data[0], data[1], data[2]];
    let differing = 0;
    const colours = new Set();
    for (let i = 0; i < data.length; i += 4 * 7) {
      if (Math.abs(data[i] - r0) + Math.abs(data[i + 1] - g0) + Math.abs(data[i + 2] - b0) > 24) differing++;
      colours.add((data[i] << 16) | (data[i + 1] << 8) | data[i + 2]);
    }
    return { differing, colours: colours.size, sampled: data.length / (4 * 7) };
  }, screenshot.toString('base64'));
  console.log(`smoke test: ${painted.differing} of ${Math.round(painted.sampled)} sampled pixels painted, ${painted.colours} colours`);
  if (painted.differing < painted.sampled * 0.02 || painted.colours < 8) problems.push('the canvas is blank');

  // The same in a simulated cell: `?cell=conveyor` opens the conveyor's reference tree and runs
  // it against the cell (world, perception and behaviours of umbra_cells, in wasm).
  const cellUrl = new URL(url);
  cellUrl.searchParams.set('cell', 'conveyor');
  const cellPage = await openStudio(cellUrl.href, 'cell');
  await stepRun(cellPage, { settleMs: 2_000, ticks: 20, pauseMs: 100 });
  await cellPage.screenshot({ path: screenshotPath.replace(/\.png$/, '-cell.png') });

  // A 10,000-node tree (`?generated=10000`) is checked in slices of about 4 ms per frame: the
  // studio logs how each check went when it is done. The first check of a fresh page also runs
  // the analysis code for the first time (V8 compiles it then), so the test edits the tree
  // (selects the root's first child and moves it right) and looks at the check after the edit
  // too. In both the median slice must keep to the budget, and no slice may block the page for
  // 50 ms (a "long task").
  const largeUrl = new URL(url);
  largeUrl.searchParams.set('generated', '10000');
  const summaryPattern =
    /^diagnostics: checked (\d+) nodes in (\d+) frames \((\d+) steps\), slices of ([\d.]+) ms \(median\) to ([\d.]+) ms, ([\d.]+) ms in all; longest step ([\d.]+) ms \(step (\d+)\)$/;
  const summaries = [];
  const largePage = await openStudio(largeUrl.href, 'large tree', (page) => {
    page.on('console', (message) => {
      const match = summaryPattern.exec(message.text());
      if (match) summaries.push(match.slice(1).map(Number));
    });
  });
  const waitForSummaries = async (count) => {
    const deadline = Date.now() + 180_000;
    while (summaries.length < count && Date.now() < deadline) await largePage.waitForTimeout(250);
    return summaries.length >= count;
  };
  if (await waitForSummaries(1)) {
    await moveFirstChildOfRootRight(largePage);
    await waitForSummaries(2);
  }
  for (const [index, label] of ['first check', 'check after an edit'].entries()) {
    if (!summaries[index]) {
      problems.push(`the 10,000-node tree: no ${label} within 180 s`);
      continue;
    }
    const [nodes, frames, steps, medianMs, longestMs, totalMs, stepMs, step] = summaries[index];
    console.log(
      `large tree, ${label}: ${nodes} nodes in ${frames} frames (${steps} steps), slices of ${medianMs} ms (median) to ` +
        `${longestMs} ms, ${totalMs} ms in all; longest step ${stepMs} ms (step ${step})`,
    );
    if (nodes < 10_000 || frames < 2) problems.push(`${label} of the large tree was not sliced: ${nodes} nodes, ${frames} frames`);
    if (medianMs > 6) problems.push(`${label}: the median frame spent ${medianMs} ms on diagnostics (budget 3 ms and a step)`);
    if (longestMs >= 50) problems.push(`${label}: a frame spent ${longestMs} ms on diagnostics`);
  }
} finally {
  await browser.close();
}
if (problems.length > 0) {
  for (const problem of problems) console.error(problem);
  console.log('0 passed, 1 failed');
  process.exit(1);
}
console.log('1 passed, 0 failed');
