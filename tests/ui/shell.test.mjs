// The UI's shell against a real daemon: /ui/ loads with its strict CSP and
// nothing from another origin, lists the verbs, is usable by keyboard, fits
// 1280×800 and 390×844, and works with API keys (the key kept for the tab).
import { test, after, before } from "node:test";
import assert from "node:assert/strict";
import { startDaemon, launchBrowser, openPage, call, overflowsSideways, screenshot } from "./lib/harness.mjs";

let browser;
before(async () => {
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
});

test("the shell loads with a strict CSP and lists the verbs", async () => {
  const d = await startDaemon();
  try {
    await call(d.url, "POST", "/v1/verbs", { name: "approach", roles: ["agent", "place"] });
    const page = await openPage(browser, d.url);
    const res = await page.goto(d.url + "/");
    assert.equal(new URL(page.url()).pathname, "/ui/");
    const csp = res.headers()["content-security-policy"];
    assert.match(csp, /script-src 'self'/);
    assert.match(csp, /connect-src 'self'/);
    await page.getByRole("link", { name: "approach" }).waitFor();
    assert.equal(await page.getByRole("cell", { name: "agent, place" }).count(), 1);
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    await d.stop();
  }
});

test("keyboard: the sections are reachable with Tab and Enter", async () => {
  const d = await startDaemon();
  try {
    const page = await openPage(browser, d.url);
    await page.goto(d.url + "/ui/");
    await page.getByRole("heading", { name: "Verbs" }).waitFor();
    // Tab from the top: skip link, brand, then the sections.
    let reached = false;
    for (let i = 0; i < 8 && !reached; ++i) {
      await page.keyboard.press("Tab");
      reached = await page.evaluate(() => document.activeElement?.textContent === "Scenarios");
    }
    assert.ok(reached, "Tab never reached the Scenarios link");
    await page.keyboard.press("Enter");
    await page.waitForURL(/#\/scenarios$/);
    // The URL changes before the hashchange handler renders: wait for the nav to follow.
    await page.locator('nav a[aria-current="page"]').filter({ hasText: "Scenarios" }).waitFor();
    assert.equal(await page.locator('nav a[aria-current="page"]').count(), 1);
  } finally {
    await d.stop();
  }
});

test("fits a 1280×800 and a 390×844 viewport", async () => {
  const d = await startDaemon();
  try {
    for (const [w, hgt] of [[1280, 800], [390, 844]]) {
      await call(d.url, "POST", "/v1/verbs", { name: `verb-${w}`, roles: ["agent", "place"] });
      const page = await openPage(browser, d.url, { viewport: { width: w, height: hgt } });
      await page.goto(d.url + "/ui/");
      await page.getByRole("link", { name: `verb-${w}` }).waitFor();
      assert.equal(await overflowsSideways(page), false, `the verbs page scrolls sideways at ${w}×${hgt}`);
      await screenshot(page, `shell-${w}x${hgt}`);
    }
  } finally {
    await d.stop();
  }
});

test("with API keys: files are open, data needs the tab's key", async () => {
  const d = await startDaemon({ keys: ["write ui-test s3cret-key-for-the-ui-test"] });
  const key = "s3cret-key-for-the-ui-test";
  try {
    await call(d.url, "POST", "/v1/verbs", { name: "guarded", roles: ["agent"] }, { key });
    const page = await openPage(browser, d.url);
    page.verbd.expect(/401/);  // the first list, before the key is entered
    await page.goto(d.url + "/ui/");
    await page.getByRole("alert").filter({ hasText: "API key" }).waitFor();
    assert.equal(await page.getByLabel("API key").getAttribute("name"), null, "a named key field would be submitted in the URL");
    await page.getByLabel("API key").fill(key);
    await page.getByRole("button", { name: "Use" }).click();
    await page.getByRole("link", { name: "guarded" }).waitFor();
    assert.ok(!page.url().includes(key), page.url());
    // Kept for the tab (sessionStorage), so a reload still lists.
    await page.reload();
    await page.getByRole("link", { name: "guarded" }).waitFor();
    assert.equal(await page.evaluate(() => localStorage.length), 0, "the key must not be kept beyond the tab");
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    await d.stop();
  }
});

test("Enter in the key field before app.js runs never puts the key in the URL", async () => {
  const d = await startDaemon();
  const key = "s3cret-typed-too-early";
  try {
    const page = await openPage(browser, d.url);
    page.verbd.expect(/Failed to load resource/);  // app.js held back on purpose
    await page.route("**/ui/app.js", (route) => route.abort());
    await page.goto(d.url + "/ui/");
    await page.getByLabel("API key").fill(key);
    await Promise.all([page.waitForEvent("framenavigated"), page.getByLabel("API key").press("Enter")]);
    await page.waitForLoadState();
    assert.ok(!page.url().includes(key), `the key is in the URL: ${page.url()}`);
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    await d.stop();
  }
});

test("a hash that is not valid percent-encoding is Not found, not an uncaught error", async () => {
  const d = await startDaemon();
  try {
    await call(d.url, "POST", "/v1/verbs", { name: "approach", roles: ["agent"] });
    const page = await openPage(browser, d.url);
    await page.goto(d.url + "/ui/#/verbs");
    await page.getByRole("link", { name: "approach" }).waitFor();
    await page.evaluate(() => (location.hash = "#/verbs/%E0%A4"));
    await page.getByRole("heading", { name: "Not found" }).waitFor();
    assert.equal(await page.getByRole("link", { name: "approach" }).count(), 0, "the old view stayed");
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    await d.stop();
  }
});
