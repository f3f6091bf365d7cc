// Debian's Chromium, headless, driven by playwright-core, as the browser tests start it: WebGL
// on SwiftShader (the machine has no GPU and headless Chromium no WebGPU here), no sandbox (CI
// runs as root). CHROMIUM overrides the executable.
import { chromium } from 'playwright-core';

export function launchChromium() {
  return chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--no-sandbox', '--use-gl=angle', '--use-angle=swiftshader-webgl', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
  });
}

// The edit the browser tests make on a generated tree: select the root's first child (a click
// on the canvas, then Escape and two steps down) and move it right among its siblings.
export async function moveFirstChildOfRootRight(page) {
  await page.mouse.click(700, 120);
  for (const key of ['Escape', 'ArrowDown', 'ArrowDown', 'Alt+ArrowRight']) {
    await page.keyboard.press(key);
    await page.waitForTimeout(300);
  }
}
