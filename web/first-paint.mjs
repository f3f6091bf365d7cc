// Time to the first painted frame of a web build, in headless Chromium (Debian's, driven by
// playwright-core): loads URL RUNS times, each in a fresh browser context (empty cache, so the
// module is fetched, compiled and started every time), and records the page time
// (performance.now(), from the start of navigation) of the first WebGL draw call — eframe draws
// the whole frame in one go, so that is the first frame reaching the canvas. Prints one JSON
// object: the times in milliseconds, their median, minimum and maximum.
//
// Usage: node web/first-paint.mjs URL [RUNS]
import { launchChromium } from './chromium.mjs';

const [url, runsArg] = process.argv.slice(2);
if (!url) {
  console.error('usage: node web/first-paint.mjs URL [RUNS]');
  process.exit(2);
}
const runs = Number(runsArg ?? 5);
if (!Number.isInteger(runs) || runs < 1) {
  console.error(`first-paint: RUNS must be a whole number of page loads (1 or more), got ${JSON.stringify(runsArg)}`);
  process.exit(2);
}
const browser = await launchChromium();
const times = [];
try {
  for (let run = 0; run < runs; run++) {
    const context = await browser.newContext({ viewport: { width: 1400, height: 860 } });
    const page = await context.newPage();
    await page.addInitScript(() => {
      for (const api of [window.WebGL2RenderingContext, window.WebGLRenderingContext]) {
        if (!api) continue;
        for (const name of ['drawElements', 'drawArrays', 'drawElementsInstanced', 'drawArraysInstanced']) {
          const original = api.prototype[name];
          if (!original) continue;
          api.prototype[name] = function (...args) {
            if (window.firstDrawMs === undefined) window.firstDrawMs = performance.now();
            return original.apply(this, args);
          };
        }
      }
    });
    await page.goto(url, { waitUntil: 'load', timeout: 120_000 });
    await page.waitForFunction(() => window.firstDrawMs !== undefined, null, { timeout: 120_000, polling: 20 });
    times.push(Math.round(await page.evaluate(() => window.firstDrawMs)));
    await context.close();
  }
} finally {
  await browser.close();
}
const sorted = [...times].sort((a, b) => a - b);
console.log(JSON.stringify({ url, times_ms: times, median_ms: sorted[Math.floor(sorted.length / 2)], min_ms: sorted[0], max_ms: sorted[sorted.length - 1] }));
