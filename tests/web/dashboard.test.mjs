// The dashboard in headless Chromium against a real `flexlab serve`: the page
// makes its own session, draws frames, every telemetry row arrives, the reference
// slider moves the arm there, pause pauses, a watch link watches read-only, and
// the page logs no error. Run by CTest (tests/CMakeLists.txt):
//   node tests/web/dashboard.test.mjs <flexlab> <web dir> <out dir>
import { spawn } from "node:child_process";
import { mkdirSync } from "node:fs";
import { createRequire } from "node:module";
import { resolve } from "node:path";
import assert from "node:assert/strict";

const [flexlab, webDir, outDir] = process.argv.slice(2);
const require = createRequire(resolve(webDir, "package.json"));
const { chromium } = require("playwright-core");
mkdirSync(outDir, { recursive: true });

const server = spawn(flexlab, ["serve", "--port", "0", "--web", webDir, "--results", `${outDir}/results`]);
const port = await new Promise((done, reject) => {
  let out = "";
  server.stdout.on("data", (d) => {
    out += d;
    const m = out.match(/serving http:\/\/127\.0\.0\.1:(\d+)\//);
    if (m) done(Number(m[1]));
  });
  server.on("exit", (code) => reject(new Error(`flexlab serve exited ${code}: ${out}`)));
  setTimeout(() => reject(new Error("flexlab serve did not start")), 20000);
});

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--use-gl=swiftshader", "--enable-unsafe-swiftshader"],
});
const problems = [];
let failed = false;
let pageRef = null;
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  pageRef = page;
  page.on("console", (m) => { if (m.type() === "error") problems.push(`console: ${m.text()}`); });
  page.on("pageerror", (e) => problems.push(`page: ${e.message}`));
  await page.goto(`http://127.0.0.1:${port}/`);
  // Polls with page.evaluate (the page's CSP forbids the eval that waitForFunction uses).
  const until = async (fn, arg, timeout = 15000, on = page) => {
    const end = Date.now() + timeout;
    while (!(await on.evaluate(fn, arg))) {
      if (Date.now() > end) throw new Error(`timed out waiting for ${fn}`);
      await new Promise((r) => setTimeout(r, 100));
    }
  };

  await until(() => window.__flexlab.frames > 30 && window.__flexlab.status?.state === "running");
  const d1 = await page.evaluate(() => ({ ...window.__flexlab, layout: null }));
  assert.equal(d1.lost, 0, "no telemetry row lost");
  assert.ok(d1.rows > 500, `rows streamed: ${d1.rows}`);
  assert.ok(Math.abs(d1.q - Math.PI / 2) < 0.01, `holds 90°: q = ${d1.q}`);
  assert.match(await page.textContent("#connection"), /open/);

  // The reference slider: 100° → the arm goes there.
  await page.$eval("#ref", (el) => { el.value = "100"; el.dispatchEvent(new Event("change")); });
  await until(() => document.querySelector("#ref-reply").textContent === "✓");
  await until(() => Math.abs(window.__flexlab.q - 100 * Math.PI / 180) < 0.005, null, 20000);

  // The controller form: R = −1 is refused, and the error sits next to R.
  await page.fill('#controller input[data-path="R"]', "-1");
  await page.click("#controller button.apply");
  await until(() => document.querySelector('#controller input[data-path="R"]').nextSibling.textContent.includes("must be > 0"));
  // A PID from the form runs: the status reports it.
  await page.selectOption("#controller select", "pid");
  await page.click("#controller button.apply");
  await until(() => window.__flexlab.status?.controller?.type === "pid");

  // Mode shapes: loaded at the present angle, one animated; its frequency is the server's.
  await page.click("#load-modes");
  await until(() => document.querySelector("#mode").options.length > 5);
  await page.selectOption("#mode", "3");
  await until(() => window.__flexlab.mode > 1);
  await new Promise((r) => setTimeout(r, 250));  // a quarter period: the mode at its largest
  await page.screenshot({ path: `${outDir}/dashboard-mode.png` });
  await page.selectOption("#mode", "");

  // Pause; a watcher sees the same session, paused, and may not command it.
  await page.click("#pause");
  await until(() => window.__flexlab.status?.state === "paused");
  const share = await page.getAttribute("#share", "href");
  const watcher = await browser.newPage();
  watcher.on("pageerror", (e) => problems.push(`watcher: ${e.message}`));
  await watcher.goto(share);
  await until(() => window.__flexlab.status?.state === "paused", null, 15000, watcher);
  assert.ok(await watcher.evaluate(() => document.body.classList.contains("watching")));

  await page.screenshot({ path: `${outDir}/dashboard.png` });
  assert.deepEqual(problems, [], "no errors in the pages");
  console.log(`dashboard: ${d1.frames} frames, ${d1.rows} rows, screenshot ${outDir}/dashboard.png`);
} catch (e) {
  failed = true;
  console.error("dashboard test failed:", e.message, problems);
  try { console.error("spec-reply:", await pageRef?.textContent("#spec-reply")); } catch {}
} finally {
  await browser.close();
  server.kill("SIGTERM");
}
process.exit(failed ? 1 : 0);
