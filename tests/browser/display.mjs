// Opens the rider's display in Debian's chromium (never a downloaded browser), reads the shown
// values several times as the run goes on, measures the update rate the page sees, and saves a
// screenshot. Prints one JSON object on stdout for crates/torso-cli/tests/display_cli.rs.
//
//   node display.mjs URL SCREENSHOT.png [READINGS] [PHONE.png]
import { chromium } from "playwright-core";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";

const [url, shot, readingsArg, phoneShot] = process.argv.slice(2);
if (!url || !shot) {
  console.error("usage: node display.mjs URL SCREENSHOT.png [READINGS] [PHONE.png]");
  process.exit(2);
}
const wanted = Number(readingsArg || 5);
const profile = fs.mkdtempSync(path.join(os.tmpdir(), "torso-chromium-"));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: process.env.TORSO_CHROMIUM || "/usr/bin/chromium",
  headless: true,
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  viewport: { width: 1280, height: 900 },
  deviceScaleFactor: 1,
  // The page's CSP forbids eval, which waitForFunction uses; the test may bypass it.
  bypassCSP: true,
});
const errors = [];
try {
  const page = context.pages()[0] || (await context.newPage());
  page.on("pageerror", (e) => errors.push(String(e)));
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  await page.goto(url, { waitUntil: "load", timeout: 20000 });
  const read = () => page.evaluate(() => {
    const d = document.getElementById("live").dataset;
    return { step: Number(d.step), t: d.t, state: d.state, rule: d.rule, v: d.v, w: d.w, theta: d.theta,
      theta_fm: d.thetaFm, delta: d.delta, posture: d.posture, phase: d.phase,
      words: document.getElementById("words").textContent,
      v_text: document.getElementById("v").textContent, w_text: document.getElementById("w").textContent,
      theta_text: document.getElementById("theta").textContent };
  });
  // Each reading waits (with a deadline) for the page to have moved on by 40 steps.
  await page.waitForFunction(() => document.getElementById("live").dataset.step !== "", null, { timeout: 20000 });
  const readings = [];
  let prev = -1;
  for (let k = 0; k < wanted; k++) {
    await page.waitForFunction((p) => Number(document.getElementById("live").dataset.step) >= p + 40, prev, { timeout: 20000, polling: 20 });
    const r = await read();
    readings.push(r);
    prev = r.step;
  }
  const rate = await page.evaluate(() => {
    const t = window.__torso;
    const s = (t.lastAt - t.firstAt) / 1000;
    return { updates: t.updates, seconds: s, per_s: s > 0 ? (t.updates - 1) / s : 0, bytes_per_update: t.updates ? t.bytes / t.updates : 0 };
  });
  await page.screenshot({ path: shot, fullPage: true });
  if (phoneShot) {
    await page.setViewportSize({ width: 390, height: 844 });
    await page.waitForFunction((p) => Number(document.getElementById("live").dataset.step) > p, prev, { timeout: 20000 });
    await page.screenshot({ path: phoneShot, fullPage: true });
  }
  console.log(JSON.stringify({ readings, rate, errors }));
} finally {
  await context.close();
  fs.rmSync(profile, { recursive: true, force: true });
}
