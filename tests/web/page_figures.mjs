// The dashboard's page-load and frame-rate figures with the teaching panels open
// (docs/performance.md, "Dashboard (browser)"): not a test — a measurement against a
// running server. For each of 3 fresh pages at 1400 × 900: navigation → the first
// telemetry frame drawn (window.__flexlab.firstFrameMs) and DOMContentLoaded; then with
// the lab sheet lqr_weights picked, two steps in the step table, the loop analysis and the
// Bode plots and pole map loaded, 10 s of requestAnimationFrame intervals and 3D redraws.
//   build/server/flexlab serve --port 8099 --web web &
//   node tests/web/page_figures.mjs http://127.0.0.1:8099/
import { createRequire } from "node:module";
import { dirname, resolve } from "node:path";
import { fileURLToPath } from "node:url";

const require = createRequire(resolve(dirname(fileURLToPath(import.meta.url)), "../../web/package.json"));
const { chromium } = require("playwright-core");
const url = process.argv[2] ?? "http://127.0.0.1:8099/";
const b = await chromium.launch({ executablePath: "/usr/bin/chromium", args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--use-gl=swiftshader", "--enable-unsafe-swiftshader"] });
const out = [];
const until = async (p, fn, t = 30000) => { const end = Date.now() + t; while (!(await p.evaluate(fn))) { if (Date.now() > end) throw new Error("timeout"); await new Promise((r) => setTimeout(r, 50)); } };
for (let run = 0; run < 3; run++) {
  const ctx = await b.newContext({ viewport: { width: 1400, height: 900 } });
  const p = await ctx.newPage();
  await p.goto(url);
  await until(p, () => window.__flexlab?.firstFrameMs != null);
  const load = await p.evaluate(() => ({ first: window.__flexlab.firstFrameMs, dcl: performance.getEntriesByType("navigation")[0].domContentLoadedEventEnd }));
  // the new panels open: the lab sheet, the step table with steps, the loop analysis and the Bode / pole map
  await p.click("#orientation-close").catch(() => {});
  await until(p, () => [...document.querySelectorAll("#lab select option")].some((o) => o.value === "lqr_weights"));
  await p.selectOption("#lab select", "lqr_weights");
  await p.click("#ref-plus"); await p.waitForTimeout(1500); await p.click("#ref-minus"); await p.waitForTimeout(1500);
  await p.click("#load-bode"); await p.click("#load-loop");
  await p.waitForTimeout(3000);
  await p.evaluate(() => { window.__flexlab.frameTimes.length = 0; window.__flexlab.drawTimes.length = 0; });
  await p.waitForTimeout(10000);
  const st = await p.evaluate(() => {
    const f = [...window.__flexlab.frameTimes].sort((a, b) => a - b), d = [...window.__flexlab.drawTimes].sort((a, b) => a - b);
    return { n: f.length, median: f[f.length >> 1], p95: f[Math.floor(0.95 * f.length)], max: f[f.length - 1], dropped: f.filter((x) => x > 25).length,
      draws: d.length, dmedian: d[d.length >> 1], dp95: d[Math.floor(0.95 * d.length)], steps: window.__flexlab.status.steps.length };
  });
  out.push({ ...load, ...st });
  await p.evaluate(async () => { await fetch(`/api/sessions/${window.__flexlab.session}`, { method: "DELETE" }).catch(() => {}); });
  await ctx.close();
}
console.log(JSON.stringify(out, null, 1));
await b.close();
