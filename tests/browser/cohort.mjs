// A batch's index.html and a design's report.html in a real browser:
// Debian's Chromium driven by playwright-core (installed into
// target/browser-test when missing, as designer.mjs does).
//
//   node tests/browser/cohort.mjs --cohort DIR --report FILE --shots DIR
//
// index.html: the table sorts by a clicked column (body mass ascending, then
// descending), every person's left and right outlines are overlaid with an
// asymmetry figure, the cohort plot is there, and the page runs without
// script errors. report.html (a multi-load-case design): the maker's table
// comes first, every load case has an achieved curve and the error plot is
// in the target's unit. A full-page screenshot of each must be a PNG of the
// asked width that is not blank (many distinct colours).

import fs from "node:fs";
import path from "node:path";
import { chromium_path, playwright } from "./setup.mjs";
import zlib from "node:zlib";

const args = process.argv.slice(2);
const option = (name) => {
  const i = args.indexOf(name);
  if (i < 0) throw new Error(`missing ${name}`);
  return path.resolve(args[i + 1]);
};
const cohortDir = option("--cohort");
const reportFile = option("--report");
const shots = option("--shots");
const WIDTH = 1400;


let failures = 0;
function check(ok, what) {
  console.log(`cohort browser check: ${ok ? "ok" : "FAILED"}: ${what}`);
  if (!ok) failures += 1;
}

/** Width, height and a sample of distinct colours of a PNG (8-bit RGB or RGBA). */
function pngStats(file) {
  const data = fs.readFileSync(file);
  if (data.subarray(0, 8).toString("binary") !== "\x89PNG\r\n\x1a\n") return null;
  const width = data.readUInt32BE(16), height = data.readUInt32BE(20);
  const channels = { 2: 3, 6: 4 }[data[25]] || 3;
  const idat = [];
  for (let at = 8; at < data.length; ) {
    const n = data.readUInt32BE(at), kind = data.subarray(at + 4, at + 8).toString("ascii");
    if (kind === "IDAT") idat.push(data.subarray(at + 8, at + 8 + n));
    at += 12 + n;
  }
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const colours = new Set();
  // Filtered bytes, not pixels, but a blank page has a handful of values either way.
  for (let i = 1; i + channels < raw.length; i += 997) colours.add(raw.subarray(i, i + 3).toString("hex"));
  return { width, height, colours: colours.size };
}

async function screenshot(page, name) {
  const file = path.join(shots, name);
  await page.screenshot({ path: file, fullPage: true });
  const s = pngStats(file);
  check(s && s.width === WIDTH && s.height >= 600 && s.colours > 20,
    `${name} is a ${s ? `${s.width}×${s.height} PNG with ${s.colours} colours sampled` : "broken PNG"}`);
}

async function cohortPage(browser) {
  const page = await browser.newPage({ viewport: { width: WIDTH, height: 900 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto("file://" + path.join(cohortDir, "index.html"));
  const headers = await page.$$eval("#rows thead th", (ths) => ths.map((t) => t.textContent));
  const col = headers.indexOf("body mass (kg)");
  check(col >= 0, `the table has a body mass column (${headers.length} columns)`);
  const masses = () => page.$$eval("#rows tbody tr", (rows, i) => rows.map((r) => parseFloat(r.cells[i].textContent)), col);
  const before = await masses();
  const th = page.locator("#rows thead th").nth(col);
  await th.click();
  const up = await masses();
  await th.click();
  const down = await masses();
  const sorted = (a, dir) => a.every((v, i) => i === 0 || dir * (v - a[i - 1]) >= 0);
  check(before.length >= 4 && up.length === before.length, `${before.length} rows`);
  check(sorted(up, 1) && up[0] < up[up.length - 1],
    `one click sorts by body mass ascending (${up.slice(0, 4).join(", ")}, …)`);
  check(sorted(down, -1) && down[0] > down[down.length - 1], `a second click sorts descending (${down.slice(0, 4).join(", ")}, …)`);
  const pairs = await page.$$eval("#pairs figure", (fs) => fs.map((f) => ({
    paths: f.querySelectorAll("svg path, svg polyline, svg polygon").length,
    caption: f.querySelector("figcaption")?.textContent || "",
  })));
  check(pairs.length >= 2 && pairs.every((p) => p.paths >= 2 && /asymmetry [0-9.]+ mm RMS/.test(p.caption)),
    `${pairs.length} people with left and right overlaid and an asymmetry figure (${pairs[0]?.caption})`);
  const plot = await page.$$eval("#cohort-plot svg", (s) => s.length);
  check(plot === 1, "the cohort plot is on the page");
  await screenshot(page, "cohort-index.png");
  check(errors.length === 0, `no script errors on index.html ${errors.join("; ")}`);
  await page.close();
}

async function reportPage(browser) {
  const page = await browser.newPage({ viewport: { width: WIDTH, height: 900 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto("file://" + reportFile);
  const first = await page.$eval("h2", (h) => h.textContent);
  check(/For making/.test(first), `the first section is "For making" (${first})`);
  const text = await page.evaluate(() => document.body.innerText + document.body.innerHTML);
  const cases = new Set(text.match(/achieved, [0-9]+ kg/g) || []);
  check(cases.size >= 3, `an achieved curve per load case (${[...cases].join(", ")})`);
  check(/x error \(mm\)/.test(text), "the error plot is in mm");
  await screenshot(page, "design-report.png");
  check(errors.length === 0, `no script errors on report.html ${errors.join("; ")}`);
  await page.close();
}

const { chromium } = playwright();
const browser = await chromium.launch({ executablePath: chromium_path, args: ["--no-sandbox", "--disable-gpu"] });
try {
  await cohortPage(browser);
  await reportPage(browser);
} finally {
  await browser.close();
}
if (failures > 0) {
  console.log(`cohort browser check: ${failures} FAILED`);
  process.exit(1);
}
console.log("cohort browser check: all ok");
