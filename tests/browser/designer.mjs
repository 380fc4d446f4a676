// The designer in a real browser: Debian's Chromium driven by playwright-core.
//
//   node tests/browser/designer.mjs [--bin target/debug/kinshape] [--bench N]
//
// Installs playwright-core into target/browser-test when it is missing,
// starts `kinshape serve --port 0`, and checks: the page loads and designs,
// a dragged target point re-designs (the outline changes, the RMS is
// shown), r_min above r_max shows the field error beside the control, the
// DXF downloads and parses, the downloaded problem reproduces the shape
// with `kinshape design`, and a foreign Origin or a missing token is
// refused. With --bench N it instead times N scripted drags on
// recover_ks2: edit → the first redrawn outline (the first iteration's
// iterate, streamed with its event) and →
// the final redrawn shape, the server's solve time beside them, and where
// the time went (the server's stages, the page's drawing, iterations).

import { spawn, spawnSync } from "node:child_process";
import fs from "node:fs";
import http from "node:http";
import os from "node:os";
import path from "node:path";
import { chromium_path, playwright, root } from "./setup.mjs";
import readline from "node:readline";

const args = process.argv.slice(2);
const option = (name, fallback) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : fallback;
};
const bin = path.resolve(option("--bin", path.join(process.env.CARGO_TARGET_DIR || path.join(root, "target"), "debug/kinshape")));
const bench = Number(option("--bench", 0));
const dragPx = Number(option("--drag", 12));


async function startServer() {
  const child = spawn(bin, ["serve", "--port", "0"], { stdio: ["ignore", "pipe", "inherit"] });
  const lines = readline.createInterface({ input: child.stdout });
  const url = await new Promise((resolve, reject) => {
    child.on("exit", (code) => reject(new Error(`kinshape serve exited with ${code}`)));
    lines.on("line", (l) => {
      const m = l.match(/(http:\/\/\S+)/);
      if (m) resolve(m[1]);
    });
  });
  return { child, url };
}

// A raw request (node's http lets us set Origin as a foreign page would).
function raw(url, { method = "POST", headers = {}, body = "" } = {}) {
  return new Promise((resolve, reject) => {
    const r = http.request(url, { method, headers }, (res) => {
      let text = "";
      res.on("data", (d) => (text += d));
      res.on("end", () => resolve({ status: res.statusCode, text }));
    });
    r.on("error", reject);
    r.end(body);
  });
}

let passed = 0, failed = 0;
async function check(name, f) {
  try {
    await f();
    passed++;
    console.log(`ok   ${name}`);
  } catch (e) {
    failed++;
    console.log(`FAIL ${name}: ${e.stack || e}`);
  }
}
function assert(cond, message) {
  if (!cond) throw new Error(message);
}

const renders = (page) => page.$eval("#outline", (e) => Number(e.dataset.renders || 0));
async function waitRenders(page, above, timeout = 60000) {
  await page.waitForFunction((n) => Number(document.getElementById("outline").dataset.renders || 0) > n, above, { timeout });
}

// Drag target handle `index` by `dy` pixels.
async function drag(page, index, dy) {
  const box = await (await page.$(`#target-plot circle.handle[data-index="${index}"]`)).boundingBox();
  const [x, y] = [box.x + box.width / 2, box.y + box.height / 2];
  await page.mouse.move(x, y);
  await page.mouse.down();
  await page.mouse.move(x, y + dy / 2, { steps: 3 });
  await page.mouse.move(x, y + dy, { steps: 3 });
  await page.mouse.up();
}

// The pairs of a DXF file: (group code, value); throws if it is not one.
function dxfPairs(text) {
  const lines = text.split(/\r?\n/);
  if (lines[lines.length - 1] === "") lines.pop();
  assert(lines.length % 2 === 0, "a DXF has an even number of lines");
  const pairs = [];
  for (let i = 0; i < lines.length; i += 2) {
    const code = Number(lines[i].trim());
    assert(Number.isInteger(code), `line ${i + 1}: expected a group code, got '${lines[i]}'`);
    pairs.push([code, lines[i + 1].trim()]);
  }
  return pairs;
}

async function functional(page, url) {
  await check("the page loads, designs and shows the RMS", async () => {
    await page.goto(url);
    await waitRenders(page, 0);
    const rms = await page.textContent("#rms");
    assert(/\d.*mm/.test(rms), `RMS shown: '${rms}'`);
    const rows = await page.$$eval("#constraints tbody tr", (r) => r.length);
    assert(rows >= 3, `constraint margins listed (${rows})`);
  });
  await check("dragging a target point re-designs: the outline changes and the RMS is shown", async () => {
    const before = await page.getAttribute("#outline-now", "d");
    const n = await renders(page);
    const drops = await page.evaluate(() => window.kinshape.latencies.length);
    await drag(page, 4, -30);
    await page.waitForFunction((k) => window.kinshape.latencies.length > k, drops, { timeout: 60000 });
    assert((await renders(page)) > n, "redrawn");
    const after = await page.getAttribute("#outline-now", "d");
    assert(after !== before, "the outline changed");
    assert(/\d.*mm/.test(await page.textContent("#rms")), "RMS shown");
    assert(await page.$("#outline .outline-before"), "the previous outline drawn beside it");
    const edit = await page.evaluate(() => window.kinshape.edits.at(-1));
    assert(edit.streamed_first, "an iterate's outline was drawn before the result");
    const solver = await page.evaluate(() => JSON.parse(window.kinshape.sentBody).design.solver);
    assert(solver.stagnation && solver.stagnation.steps === 2 && solver.max_iterations <= 8,
      `the re-design's exploring settings are in the problem sent: ${JSON.stringify(solver)}`);
  });
  await check("a problem with an uncertainty section shows its band as built", async () => {
    await page.selectOption("#preset", "robust/gems_default.json");
    await page.waitForFunction(() => window.kinshape.result && window.kinshape.result.band, null, { timeout: 240000 });
    assert(await page.$("#target-plot path.band"), "the p5–p95 band is drawn behind the target");
    const label = await page.textContent("#band-label");
    assert(/p5–p95 as built over \d+ samples/.test(label), `the caption says what is shaded: '${label}'`);
    await page.selectOption("#preset", "gems_default.json");
    await page.waitForFunction(() => window.kinshape.result && !window.kinshape.result.band, null, { timeout: 120000 });
    assert(!(await page.$("#target-plot path.band")), "no band without an uncertainty section");
  });
  await check("r_min above r_max shows the field error beside r_min", async () => {
    await page.fill("#r_min", "90");
    await page.dispatchEvent("#r_min", "change");
    const sel = 'label[data-field="design.constraints.r_min"] .field-error';
    await page.waitForFunction((s) => document.querySelector(s).textContent.includes("r_min < r_max"), sel, { timeout: 30000 });
    const text = await page.textContent(sel);
    assert(text.includes("design.constraints.r_min"), `the CLI's message with its field: '${text}'`);
    const n = await renders(page);
    await page.fill("#r_min", "20");
    await page.dispatchEvent("#r_min", "change");
    await waitRenders(page, n);
    assert((await page.textContent(sel)) === "", "the error clears once fixed");
  });
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), "kinshape-browser-"));
  await check("the DXF downloads and parses", async () => {
    const [download] = await Promise.all([page.waitForEvent("download"), page.click("#dl-dxf")]);
    const file = path.join(dir, "part.dxf");
    await download.saveAs(file);
    const pairs = dxfPairs(fs.readFileSync(file, "utf8"));
    assert(pairs[pairs.length - 1][1] === "EOF", "ends with EOF");
    const entities = pairs.filter(([c]) => c === 0).map(([, v]) => v);
    assert(entities.includes("LWPOLYLINE") && entities.includes("CIRCLE"), `outline and axle hole: ${entities}`);
    const vertices = pairs.filter(([c]) => c === 10).length;
    assert(vertices > 20, `outline vertices: ${vertices}`);
  });
  await check("the downloaded problem reproduces the page's shape with kinshape design", async () => {
    const [download] = await Promise.all([page.waitForEvent("download"), page.click("#dl-problem")]);
    const file = path.join(dir, "problem.json");
    await download.saveAs(file);
    const out = spawnSync(bin, ["design", file, "-o", path.join(dir, "out"), "--json"], { encoding: "utf8" });
    assert(out.status === 0, `kinshape design: ${out.stderr}`);
    const cli = JSON.parse(fs.readFileSync(path.join(dir, "out/shape.json"), "utf8"));
    const shown = await page.evaluate(() => window.kinshape.result.shape);
    assert(JSON.stringify(cli.definition) === JSON.stringify(shown.definition), "same spline");
    assert(JSON.stringify(cli.samples) === JSON.stringify(shown.samples), "same samples");
  });
  fs.rmSync(dir, { recursive: true, force: true });
  await check("a foreign Origin or a missing token is refused", async () => {
    const token = new URL(url).searchParams.get("token");
    const api = new URL("/api/simulate", url).href;
    const body = await page.evaluate(() => window.kinshape.sentBody);
    const none = await raw(api, { body, headers: { "Content-Type": "application/json" } });
    assert(none.status === 401, `no token: ${none.status}`);
    const foreign = await raw(api, { body, headers: { "X-Kinshape-Token": token, Origin: "http://evil.example" } });
    assert(foreign.status === 403, `foreign Origin: ${foreign.status}`);
    const own = await raw(api, { body, headers: { "X-Kinshape-Token": token, Origin: new URL(url).origin } });
    assert(own.status === 200, `own Origin: ${own.status} ${own.text.slice(0, 200)}`);
    // The page itself without the token: the API refuses it.
    const inPage = await page.evaluate(async (b) => (await fetch("/api/simulate", { method: "POST", body: b })).status, body);
    assert(inPage === 401, `in the page without the token: ${inPage}`);
  });
}

const quantile = (xs, q) => {
  const s = xs.slice().sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.floor(q * s.length))];
};

async function latency(page, url, count) {
  await page.goto(url);
  await page.selectOption("#preset", "bench_recover_ks2.json");
  await page.waitForFunction(() => window.kinshape.result && window.kinshape.result.summary.name.includes("recover_ks2"), null, { timeout: 120000 });
  await page.evaluate(() => Object.assign(window.kinshape, { latencies: [], firstLatencies: [], solveTimes: [], edits: [], cancelled: 0 }));
  for (let i = 0; i < count; i++) {
    await drag(page, 1 + (i % 7), i % 2 ? dragPx : -dragPx);
    await page.waitForFunction((k) => window.kinshape.latencies.length > k, i, { timeout: 60000 }).catch(async (e) => {
      const seen = await page.evaluate(() => [document.getElementById("status").textContent, document.getElementById("error").textContent]);
      throw new Error(`drag ${i}: no redraw (status '${seen[0]}', error '${seen[1]}'): ${e.message}`);
    });
  }
  const { latencies, firstLatencies, solveTimes, edits, cancelled } = await page.evaluate(() => window.kinshape);
  const f = (v) => v.toFixed(1);
  const row = (name, xs) => console.log(`  ${name.padEnd(34)} p50 ${f(quantile(xs, 0.5)).padStart(6)} ms  p95 ${f(quantile(xs, 0.95)).padStart(6)} ms  max ${f(Math.max(...xs)).padStart(6)} ms`);
  const col = (key) => edits.map((e) => e[key]);
  const its = col("iterations");
  const stops = {};
  for (const e of edits) stops[e.stop] = (stops[e.stop] || 0) + 1;
  const body = await page.evaluate(() => JSON.parse(window.kinshape.sentBody).design.solver);
  const load = os.loadavg().map((l) => l.toFixed(1)).join(", ");
  console.log(`designer latency over ${count} drags of ${dragPx} px on recover_ks2 (16 knots, 96 target samples; solver ${JSON.stringify(body)}; ${os.cpus().length} cores, load average ${load}):`);
  row("edit → first redrawn outline", firstLatencies);
  row("edit → final redrawn shape", latencies);
  row("server: solve (summary wall_s)", solveTimes);
  row("page: edit → request sent", col("sent_ms"));
  row("page: edit → the stream's start", col("started_ms"));
  const timed = edits.filter((e) => e.headers_ms !== undefined);
  if (timed.length) {
    const tcol = (key) => timed.map((e) => e[key]);
    row("browser: sent → request written", tcol("connect_ms"));
    row("browser: request → response headers", tcol("headers_ms"));
  }
  row("page: edit → the result received", col("result_ms"));
  row("server: reading the body", col("read_ms"));
  row("server: waiting for the older edit", col("queued_ms"));
  row("server: validation", col("prepare_ms"));
  row("server: solve and its report", col("solve_ms"));
  row("server: solve start → 1st event", col("first_event_ms"));
  row("server: building/sending events", col("events_ms"));
  row("server: response (designed run)", col("respond_ms"));
  row("page: drawing the result", col("draw_ms"));
  console.log(`  iterations per edit: p50 ${quantile(its, 0.5)}, p95 ${quantile(its, 0.95)}, max ${Math.max(...its)}; stops ${JSON.stringify(stops)}; an iterate drawn before the result in ${edits.filter((e) => e.streamed_first).length}/${edits.length}; designs superseded ${cancelled}; requests on a new connection ${edits.filter((e) => e.new_connection).length}/${edits.length}`);
}

async function main() {
  assert(fs.existsSync(bin), `no kinshape binary at ${bin} (cargo build first, or --bin PATH)`);
  const { chromium } = playwright();
  const { child, url } = await startServer();
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), "kinshape-chromium-"));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: chromium_path,
    headless: true,
    acceptDownloads: true,
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
      "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  });
  try {
    const page = context.pages()[0] || (await context.newPage());
    page.on("pageerror", (e) => console.log(`page error: ${e.message}`));
    if (bench > 0) await latency(page, url, bench);
    else await functional(page, url);
  } finally {
    await context.close();
    child.kill();
    fs.rmSync(profile, { recursive: true, force: true });
  }
  if (bench === 0) console.log(`${passed} passed, ${failed} failed`);
  process.exit(failed ? 1 : 0);
}

main().catch((e) => {
  console.log(`FAIL ${e.stack || e}`);
  console.log(`${passed} passed, ${failed + 1} failed`);
  process.exit(1);
});
