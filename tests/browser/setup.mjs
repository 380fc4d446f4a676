// What every browser check shares: the repository's root, Debian's
// Chromium, and playwright-core (npm), installed into target/browser-test
// when missing (a browser download fails on these machines: the system's
// Chromium is driven instead).

import { execFileSync } from "node:child_process";
import { createRequire } from "node:module";
import fs from "node:fs";
import path from "node:path";

export const root = path.resolve(path.dirname(new URL(import.meta.url).pathname), "../..");
export const chromium_path = process.env.CHROMIUM || "/usr/bin/chromium";

export function playwright() {
  const dir = path.join(root, "target/browser-test");
  const req = createRequire(path.join(dir, "package.json"));
  try {
    return req("playwright-core");
  } catch {
    fs.mkdirSync(dir, { recursive: true });
    if (!fs.existsSync(path.join(dir, "package.json"))) {
      fs.writeFileSync(path.join(dir, "package.json"), '{"name": "kinshape-browser-test", "private": true}\n');
    }
    execFileSync("npm", ["install", "--no-audit", "--no-fund", "playwright-core@1.66.0"], { cwd: dir, stdio: "inherit" });
    return req("playwright-core");
  }
}
