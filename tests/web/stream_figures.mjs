// The streaming figures (docs/performance.md "Streaming to a classroom"): not a test — a
// measurement. Starts `flexlab serve` (with and without permessage-deflate), loads a page
// through a counting TCP proxy (wire_bytes.mjs) in headless Chromium and counts what it
// receives on the wire over 10 s of steady streaming, HTTP polls included.
//   node tests/web/stream_figures.mjs build/server/flexlab web
import { spawn } from "node:child_process";
import { createRequire } from "node:module";
import { resolve } from "node:path";
import { countingProxy } from "./wire_bytes.mjs";

const [flexlab, webDir] = process.argv.slice(2);
const require = createRequire(resolve(webDir, "package.json"));
const { chromium } = require("playwright-core");
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
  "--disable-background-networking", "--disable-component-update", "--disable-sync", "--use-gl=swiftshader", "--enable-unsafe-swiftshader"] });
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// record: the page records meanwhile (every column, float64: what protocol 2 sent all the time).
async function measure(deflate, query, record = false, seconds = 10) {
  const proxy = await countingProxy();
  const args = ["serve", "--port", "0", "--web", webDir, "--allow-origin", `http://127.0.0.1:${proxy.port}`];
  if (!deflate) args.push("--no-ws-deflate");
  const server = spawn(flexlab, args);
  proxy.target = await new Promise((done) => {
    let out = "";
    server.stdout.on("data", (d) => { out += d; const m = out.match(/serving http:\/\/127\.0\.0\.1:(\d+)\//); if (m) done(Number(m[1])); });
  });
  const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  await page.goto(`http://127.0.0.1:${proxy.port}/${query}`);
  const end = Date.now() + 20000;
  while (!(await page.evaluate(() => window.__flexlab?.subscription?.precision === "float32" && window.__flexlab.frames > 60))) {
    if (Date.now() > end) throw new Error("no subscribed frames");
    await sleep(100);
  }
  if (record) {
    await page.click("#orientation-close").catch(() => {});
    await page.click("#record");
    const until = Date.now() + 5000;
    while (!(await page.evaluate(() => window.__flexlab.subscription?.precision === "float64"))) {
      if (Date.now() > until) throw new Error("the recording did not subscribe");
      await sleep(50);
    }
  }
  await sleep(1000);
  const at = async () => ({ bytes: proxy.down, ...(await page.evaluate(() => ({ rows: window.__flexlab.rows, lost: window.__flexlab.lost, frames: window.__flexlab.frames,
    columns: window.__flexlab.subscription.columns.length, width: window.__flexlab.layout.columns.length }))) });
  const a = await at();
  await sleep(seconds * 1000);
  const b = await at();
  await page.close();
  proxy.close();
  server.kill("SIGTERM");
  return { page: query || "/", deflate, record, mbit_per_s: +(((b.bytes - a.bytes) * 8) / seconds / 1e6).toFixed(3), kB_per_s: +((b.bytes - a.bytes) / seconds / 1e3).toFixed(1),
    bytes_per_frame: Math.round((b.bytes - a.bytes) / (b.frames - a.frames)), frames: b.frames - a.frames, rows: b.rows - a.rows, lost: b.lost,
    columns: `${b.columns} of ${b.width}` };
}

const out = [];
for (const query of ["", "?preset=live_feriba3"]) for (const deflate of [true, false]) out.push(await measure(deflate, query));
for (const deflate of [true, false]) out.push(await measure(deflate, "", true));
console.log(JSON.stringify(out, null, 1));
await browser.close();
