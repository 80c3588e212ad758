// The browser tests' harness: a real daemon on a free port with its own
// database, Debian's Chromium driven by Playwright (playwright-core, pinned
// in tests/ui/package-lock.json, installed by deploy/install-deps.sh), and
// checks every UI test wants: no request leaves the daemon's origin, no
// console error, no Content-Security-Policy violation.
//
// Environment (set by tests/CMakeLists.txt): VERBD_BIN, the verbd binary;
// VERBD_UI_SCREENSHOTS, where screenshots go; VERBD_SHARED_DATA, the
// authors' data; VERBD_CHROMIUM, the browser (default /usr/bin/chromium).
// When Chromium cannot start, the test exits with SKIP (77) and says why.
import { spawn } from "node:child_process";
import { mkdtempSync, mkdirSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { createRequire } from "node:module";

export const SKIP = 77;
const require = createRequire(import.meta.url);
let chromium;
try {
  ({ chromium } = require("playwright-core"));
} catch {
  // Not a skip: the install script puts it there, so its absence is a broken set-up.
  console.error("playwright-core is not installed in tests/ui/node_modules: run `bash deploy/install-deps.sh` (or `make test`)");
  process.exit(1);
}

export const shots = process.env.VERBD_UI_SCREENSHOTS ?? join(tmpdir(), "verbd-ui-screenshots");
export const sharedData = process.env.VERBD_SHARED_DATA ?? "";

// Starts `verbd serve` on 127.0.0.1:0; resolves {url, dir, stop()} once it
// prints where it listens. `args`: more serve flags; `keys`: lines of a key
// file (then the daemon needs keys); `env`: variables to set or override
// for the daemon (e.g. a PATH without Graphviz).
export async function startDaemon({ args = [], keys = null, env = {} } = {}) {
  const bin = process.env.VERBD_BIN;
  if (!bin) throw new Error("VERBD_BIN is not set (run through ctest)");
  const dir = mkdtempSync(join(tmpdir(), "verbd-ui-"));
  const all = ["serve", "--listen", "127.0.0.1:0", "--db", join(dir, "verbd.db"), "--log-level", "warn", ...args];
  if (keys) {
    writeFileSync(join(dir, "keys"), keys.join("\n") + "\n", { mode: 0o600 });
    all.push("--api-keys", join(dir, "keys"));
  }
  const child = spawn(bin, all, { stdio: ["ignore", "pipe", "pipe"], env: { ...process.env, ...env } });
  let log = "";
  child.stderr.on("data", (d) => (log += d));
  const url = await new Promise((resolve, reject) => {
    let out = "";
    const timer = setTimeout(() => reject(new Error(`verbd did not start in 20 s: ${log}`)), 20000);
    child.stdout.on("data", (d) => {
      out += d;
      const m = out.match(/verbd listening on (http:\/\/\S+)/);
      if (m) {
        clearTimeout(timer);
        resolve(m[1]);
      }
    });
    child.on("exit", (code) => reject(new Error(`verbd exited with ${code}: ${log}`)));
  });
  const stop = async () => {
    if (child.exitCode === null) {
      child.kill("SIGTERM");
      await new Promise((r) => child.once("exit", r));
    }
    rmSync(dir, { recursive: true, force: true });
  };
  return { url, dir, stop, log: () => log };
}

// Launches Chromium headless, or exits the test with SKIP saying why.
export async function launchBrowser() {
  const executablePath = process.env.VERBD_CHROMIUM ?? "/usr/bin/chromium";
  // Chromium's sandbox needs user namespaces, which containers and root lack.
  const args = ["--no-sandbox", "--disable-dev-shm-usage"];
  try {
    return await chromium.launch({ executablePath, args, headless: true, timeout: 30000 });
  } catch (e) {
    console.log(`SKIP: Chromium cannot start (${executablePath}): ${String(e.message).split("\n")[0]}`);
    process.exit(SKIP);
  }
}

// A page on `base` at `viewport`, recording what a UI test must never see:
// requests to another origin (they are also blocked), console errors,
// uncaught exceptions and CSP violations. page.verbd.problems() lists them.
export async function openPage(browser, base, { viewport = { width: 1280, height: 800 } } = {}) {
  const context = await browser.newContext({ viewport });
  const page = await context.newPage();
  const origin = new URL(base).origin;
  const problems = [];
  await context.route("**/*", (route) => {
    const u = new URL(route.request().url());
    if (u.origin === origin || u.protocol === "data:" || u.protocol === "blob:") return route.continue();
    problems.push(`request to another origin: ${u.href}`);
    return route.abort();
  });
  page.on("console", (m) => {
    if (m.type() === "error") problems.push(`console error: ${m.text()}`);
  });
  page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
  page.verbd = { problems: () => problems.filter((p) => !expected.some((re) => re.test(p))), expect };
  const expected = [];
  // A test that provokes an error on purpose (a 401 without a key) declares it.
  function expect(re) {
    expected.push(re);
  }
  return page;
}

export async function screenshot(page, name) {
  mkdirSync(shots, { recursive: true });
  const path = join(shots, `${name}.png`);
  await page.screenshot({ path, fullPage: false });
  return path;
}

// The REST API from the test itself (set-up and checks), with the same key.
export async function call(base, method, path, body, { key, type } = {}) {
  const headers = {};
  if (key) headers.Authorization = `Bearer ${key}`;
  let payload;
  if (body !== undefined) {
    payload = typeof body === "string" ? body : JSON.stringify(body);
    headers["Content-Type"] = type ?? "application/json";
  }
  const res = await fetch(base + path, { method, headers, body: payload });
  const text = await res.text();
  let json = null;
  try {
    json = JSON.parse(text);
  } catch {
    // not JSON
  }
  if (!res.ok) throw new Error(`${method} ${path}: ${res.status} ${text}`);
  return json ?? text;
}

// Whether the page scrolls sideways (a layout too wide for the viewport).
export async function overflowsSideways(page) {
  return page.evaluate(() => document.documentElement.scrollWidth > window.innerWidth + 1);
}
