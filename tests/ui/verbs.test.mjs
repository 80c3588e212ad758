// The verbs list and a verb's page against a real daemon: a ww3d class
// imported through the API (Kerr's approach.lisp, or a small generated class
// when the authors' data is absent), the machines drawn by Graphviz as an
// image that loads, the signature's heaviest tokens, the demonstrations
// filtered by label and source, relabelled and deleted from the page (checked
// through the API), both viewports, and a clear message when the daemon has
// no Graphviz or the verb no machine yet.
import { test, after, before } from "node:test";
import assert from "node:assert/strict";
import { existsSync, readFileSync } from "node:fs";
import { join } from "node:path";
import { startDaemon, launchBrowser, openPage, call, overflowsSideways, screenshot, sharedData } from "./lib/harness.mjs";

let browser;
before(async () => {
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
});

// Kerr's approach class, or (without the data) six generated episodes of
// the same shape: the wubble in front of the box, moving towards it, then
// touching it.
function approachLisp() {
  const file = join(sharedData, "kerr/ww3d/approach.lisp");
  if (sharedData && existsSync(file)) return { text: readFileSync(file, "utf8"), from: file };
  const episodes = [];
  for (let i = 0; i < 6; ++i) {
    const t = 10 + i;
    episodes.push(`(${i}\n (\n  ("InFrontOf(wubble,box)" 0 ${t})\n  ("Towards(wubble,box)" 2 ${t})\n` +
                  `  ("Motion(wubble,)" 2 ${t})\n  ("Collision(wubble,box)" ${t} ${t + 3})\n ))`);
  }
  return { text: episodes.join("\n") + "\n", from: "generated (no ww3d data)" };
}

const states = (n) => ({ states: Array.from({ length: n }, (_, i) => (i < n - 1 ? ["InFrontOf(wubble,box)"] : ["Collision(wubble,box)"])) });

async function setUp(d) {
  await call(d.url, "POST", "/v1/verbs", { name: "approach", roles: ["agent"] });
  const lisp = approachLisp();
  const imported = await call(d.url, "POST", "/v1/verbs/approach:import?binding=agent:wubble&label=success&wait=30s", lisp.text,
                              { type: "text/plain" });
  assert.ok(imported.imported > 0, `nothing imported from ${lisp.from}`);
  // One violation (teacher), one unlabelled robot trace.
  const v = await call(d.url, "POST", "/v1/verbs/approach/demonstrations?wait=30s",
                       { label: "violation", binding: { agent: "wubble" }, trace: states(3) });
  const r = await call(d.url, "POST", "/v1/verbs/approach/demonstrations?wait=30s",
                       { source: "robot", binding: { agent: "wubble" }, trace: states(4) });
  return { ids: imported.demonstrations, violation: v.id, robot: r.id };
}

test("the verbs list shows roles, demonstrations by label, models and training", async () => {
  const d = await startDaemon();
  try {
    const { ids } = await setUp(d);
    const page = await openPage(browser, d.url);
    await page.goto(d.url + "/ui/#/verbs");
    const row = page.locator('tr[data-verb="approach"]');
    await row.waitFor();
    const text = await row.textContent();
    assert.match(text, new RegExp(`${ids.length + 2}: ${ids.length} success · 1 violation · 1 unlabelled`));
    assert.match(text, /signature v\d+ · FSM\+ v\d+ · FSM− v\d+/);
    assert.match(text, /up to date/);
    assert.equal(await overflowsSideways(page), false);
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    await d.stop();
  }
});

test("a verb's page: machines, heaviest tokens, filter, relabel, delete", async () => {
  const d = await startDaemon();
  try {
    const { ids, violation, robot } = await setUp(d);
    const page = await openPage(browser, d.url);
    await page.goto(d.url + "/ui/#/verbs");
    await page.getByRole("link", { name: "approach" }).click();
    await page.waitForURL(/#\/verbs\/approach$/);
    await page.getByRole("heading", { name: "approach", level: 1 }).waitFor();

    // The machine pair, drawn by the daemon's Graphviz, loads as an image.
    const img = page.locator("img.machine");
    await img.waitFor();
    await page.waitForFunction(() => document.querySelector("img.machine")?.complete);
    assert.ok(await img.evaluate((el) => el.naturalWidth) > 0, "the machine image did not load");
    assert.match(await img.getAttribute("src"), /^blob:/);

    // The heaviest tokens, N of them, heaviest first.
    const tokens = page.locator("table.tokens tbody tr");
    await tokens.first().waitFor();
    const shown = await tokens.count();
    assert.ok(shown >= 1 && shown <= 10, `${shown} tokens shown`);
    await page.getByLabel("Heaviest tokens shown").fill("3");
    await page.getByLabel("Heaviest tokens shown").press("Enter");
    await page.locator("#token-note", { hasText: /The 3 heaviest of \d+ tokens/ }).waitFor();
    assert.equal(await tokens.count(), 3);
    const weights = await page.locator("table.tokens .weight-num").allTextContents();
    assert.deepEqual([...weights].map(Number), [...weights].map(Number).sort((a, b) => b - a));

    // Filter by label, then by source.
    const rows = page.locator("table.demos tbody tr");
    await rows.first().waitFor();
    await page.getByLabel("Label", { exact: true }).selectOption("violation");
    await page.locator(`table.demos tr[data-demo="${violation}"]`).waitFor();
    await page.waitForFunction(() => document.querySelectorAll("table.demos tbody tr").length === 1);
    await page.getByLabel("Label", { exact: true }).selectOption("");
    await page.getByLabel("Source", { exact: true }).selectOption("robot");
    await page.waitForFunction((id) => {
      const r = document.querySelectorAll("table.demos tbody tr");
      return r.length === 1 && r[0].dataset.demo === String(id);
    }, robot);
    await page.getByLabel("Source", { exact: true }).selectOption("");
    await page.locator(`table.demos tr[data-demo="${ids[0]}"]`).waitFor();

    // Overlapping loads: the answer of an earlier, slow load (any label)
    // arriving after the later one's (violation) is not shown.
    const slowMs = 1500;
    await page.route(/\/demonstrations\?/, async (route) => {
      if (!route.request().url().includes("label=")) await new Promise((r) => setTimeout(r, slowMs));
      await route.fallback();
    });
    await page.getByLabel("Source", { exact: true }).selectOption("teacher");  // slow: no label
    await page.getByLabel("Label", { exact: true }).selectOption("violation");  // at once
    await page.locator(`table.demos tr[data-demo="${violation}"]`).waitFor();
    await page.waitForTimeout(slowMs + 1000);
    assert.deepEqual(await rows.evaluateAll((r) => r.map((x) => Number(x.dataset.demo))), [violation],
                     "the slow answer of the earlier load replaced the later one");
    await page.unroute(/\/demonstrations\?/);
    await page.getByLabel("Label", { exact: true }).selectOption("");
    await page.getByLabel("Source", { exact: true }).selectOption("");
    await page.locator(`table.demos tr[data-demo="${ids[0]}"]`).waitFor();

    // Relabel the first success as neither, from the page.
    await page.getByLabel(`Label of demonstration ${ids[0]}`, { exact: true }).selectOption("neither");
    await page.locator(`tr[data-demo="${ids[0]}"] .row-state`, { hasText: "saved" }).waitFor();
    assert.equal((await call(d.url, "GET", `/v1/demonstrations/${ids[0]}`)).label, "neither");

    // Delete one after the confirmation; Cancel first keeps it.
    await page.getByRole("button", { name: `Delete demonstration ${ids[1]}`, exact: true }).click();
    await page.getByRole("button", { name: "Cancel" }).click();
    assert.equal((await call(d.url, "GET", `/v1/demonstrations/${ids[1]}`)).id, ids[1]);
    await page.getByRole("button", { name: `Delete demonstration ${ids[1]}`, exact: true }).click();
    await page.getByRole("button", { name: `Delete ${ids[1]}`, exact: true }).click();
    await page.locator(`tr[data-demo="${ids[1]}"]`).waitFor({ state: "detached" });
    const gone = await fetch(`${d.url}/v1/demonstrations/${ids[1]}`);
    assert.equal(gone.status, 404);
    // The facts follow: one success fewer twice (relabelled, deleted).
    await page.locator("dl.facts", { hasText: `${ids.length - 2} success · 1 violation · 1 neither · 1 unlabelled` }).waitFor();

    // Each demonstration links to the player; the list pages (20 a page).
    assert.equal(await page.getByRole("link", { name: `Play demonstration ${ids[2]}`, exact: true }).getAttribute("href"),
                 `#/play/demonstration/${ids[2]}`);
    if (ids.length + 1 > 20) {
      assert.equal(await rows.count(), 19);  // one deleted from the first 20
      await page.getByRole("button", { name: "Next page" }).click();
      await page.locator(`table.demos tr[data-demo="${violation}"]`).waitFor();
      await page.getByRole("button", { name: "Previous page" }).click();
      await page.locator(`table.demos tr[data-demo="${ids[2]}"]`).waitFor();
    }

    assert.equal(await overflowsSideways(page), false);
    // The README's screenshot: the machines, the tokens and the first demonstrations.
    await page.getByLabel("Heaviest tokens shown").fill("5");
    await page.getByLabel("Heaviest tokens shown").press("Enter");
    await page.locator("#token-note", { hasText: /The 5 heaviest/ }).waitFor();
    await page.setViewportSize({ width: 1280, height: 1240 });
    await page.evaluate(() => window.scrollTo(0, 0));
    await screenshot(page, "verb");
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    await d.stop();
  }
});

test("a verb's page fits 390×844 and 1280×800", async () => {
  const d = await startDaemon();
  try {
    await setUp(d);
    for (const [w, hgt] of [[1280, 800], [390, 844]]) {
      const page = await openPage(browser, d.url, { viewport: { width: w, height: hgt } });
      await page.goto(d.url + "/ui/#/verbs");
      await page.locator('tr[data-verb="approach"]').waitFor();
      assert.equal(await overflowsSideways(page), false, `the verbs list scrolls sideways at ${w}×${hgt}`);
      await screenshot(page, `verbs-${w}x${hgt}`);
      await page.goto(d.url + "/ui/#/verbs/approach");
      await page.locator("img.machine").waitFor();
      await page.locator("table.demos tbody tr").first().waitFor();
      await page.locator("svg.curve").waitFor();
      assert.equal(await overflowsSideways(page), false, `the verb page scrolls sideways at ${w}×${hgt}`);
      await screenshot(page, `verb-${w}x${hgt}`);
      assert.deepEqual(page.verbd.problems(), []);
      await page.context().close();
    }
  } finally {
    await d.stop();
  }
});

test("keyboard: relabel and delete without a mouse; focus follows the confirmation", async () => {
  const d = await startDaemon();
  try {
    const { ids } = await setUp(d);
    const page = await openPage(browser, d.url);
    await page.goto(d.url + "/ui/#/verbs/approach");
    const select = page.getByLabel(`Label of demonstration ${ids[3]}`, { exact: true });
    await select.focus();
    await page.keyboard.press("ArrowDown");  // success → violation
    await page.locator(`tr[data-demo="${ids[3]}"] .row-state`, { hasText: "saved" }).waitFor();
    assert.equal((await call(d.url, "GET", `/v1/demonstrations/${ids[3]}`)).label, "violation");
    await page.getByRole("button", { name: `Delete demonstration ${ids[4]}`, exact: true }).focus();
    await page.keyboard.press("Enter");
    assert.equal(await page.evaluate(() => document.activeElement.textContent), "Cancel");
    await page.keyboard.press("Enter");  // Cancel: the Delete button again, focused
    assert.equal(await page.evaluate(() => document.activeElement.getAttribute("aria-label")), `Delete demonstration ${ids[4]}`);
    await page.keyboard.press("Enter");
    await page.keyboard.press("Shift+Tab");  // from Cancel back to the confirming button
    await page.keyboard.press("Enter");
    await page.locator(`tr[data-demo="${ids[4]}"]`).waitFor({ state: "detached" });
    assert.equal((await fetch(`${d.url}/v1/demonstrations/${ids[4]}`)).status, 404);
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    await d.stop();
  }
});

test("with API keys: the machine image and the model events carry the tab's key", async () => {
  const key = "s3cret-key-for-the-verb-page";
  const d = await startDaemon({ keys: [`write ui-test ${key}`] });
  try {
    await call(d.url, "POST", "/v1/verbs", { name: "approach", roles: ["agent"] }, { key });
    await call(d.url, "POST", "/v1/verbs/approach/demonstrations?wait=30s",
               { label: "success", binding: { agent: "wubble" }, trace: states(3) }, { key });
    const page = await openPage(browser, d.url);
    page.verbd.expect(/status of 401/);  // the first load, before the key is entered
    await page.goto(d.url + "/ui/#/verbs/approach");
    await page.getByRole("alert").filter({ hasText: "API key" }).waitFor();
    await page.getByLabel("API key").fill(key);
    await page.getByRole("button", { name: "Use" }).click();
    await page.waitForFunction(() => document.querySelector("img.machine")?.naturalWidth > 0);
    await page.locator("table.tokens tbody tr").first().waitFor();
    const first = await page.locator("img.machine").getAttribute("src");
    // Full size, in the page (no link to a blob URL that the page revokes).
    assert.equal(await page.locator('a[href^="blob:"]').count(), 0);
    const full = page.getByRole("button", { name: "Full size" });
    await full.click();
    assert.equal(await full.getAttribute("aria-pressed"), "true");
    assert.equal(await page.locator("img.machine").evaluate((el) => getComputedStyle(el).maxWidth), "none");
    // A violation builds the negative machine: the page hears it over the
    // model events (with the key) and redraws.
    await call(d.url, "POST", "/v1/verbs/approach/demonstrations?wait=30s",
               { label: "violation", binding: { agent: "wubble" }, trace: states(5) }, { key });
    await page.locator("figcaption", { hasText: /negative machine v\d+ \(1 trace\)/ }).waitFor({ timeout: 10000 }).catch(async (e) => {
      throw new Error(`${e.message}; the caption: ${await page.locator(".machines figcaption").textContent()}; facts: ${await page.locator("dl.facts").textContent()}`);
    });
    // The new drawing has a URL of its own; the old one is revoked, not kept
    // until the page is left; the size chosen stays.
    const second = await page.locator("img.machine").getAttribute("src");
    assert.notEqual(second, first);
    page.verbd.expect(/ERR_FILE_NOT_FOUND/);  // the revoked URL, loaded below on purpose
    // (as an image: the CSP's connect-src 'self' keeps fetch() off blob: URLs)
    const revoked = (u) => page.evaluate((x) => new Promise((resolve) => {
      const img = new Image();
      img.onload = () => resolve(false);
      img.onerror = () => resolve(true);
      img.src = x;
    }), u);
    assert.equal(await revoked(first), true, "the replaced drawing's blob URL is still alive");
    assert.equal(await revoked(second), false);
    assert.equal(await page.getByRole("button", { name: "Full size" }).getAttribute("aria-pressed"), "true");
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    await d.stop();
  }
});

test("model events refused 429 (the client's event share taken): the page waits Retry-After and connects", async () => {
  const d = await startDaemon({ args: ["--max-event-connections-per-client", "1"] });
  const held = new AbortController();
  try {
    await call(d.url, "POST", "/v1/verbs", { name: "approach", roles: ["agent"] });
    await call(d.url, "POST", "/v1/verbs/approach/demonstrations?wait=30s",
               { label: "success", binding: { agent: "wubble" }, trace: states(3) });
    // The one event connection this client (127.0.0.1) may hold.
    const hold = await fetch(`${d.url}/v1/verbs/approach/model/events`, { headers: { Accept: "text/event-stream" }, signal: held.signal });
    assert.equal(hold.status, 200);
    const page = await openPage(browser, d.url);
    page.verbd.expect(/status of 429/);
    const answers = [];
    page.on("response", (r) => {
      if (r.url().includes("/model/events")) answers.push(r.status());
    });
    await page.goto(d.url + "/ui/#/verbs/approach");
    await page.waitForFunction(() => document.querySelector("img.machine")?.naturalWidth > 0);
    for (let i = 0; i < 100 && !answers.includes(429); ++i) await page.waitForTimeout(100);
    assert.deepEqual(answers, [429]);
    // Freed (verbd notices the cut at its next keep-alive): the page's next try connects.
    held.abort();
    for (let i = 0; i < 300 && !answers.includes(200); ++i) await page.waitForTimeout(100);
    assert.equal(answers.at(-1), 200, `answers: ${answers}`);
    assert.equal(await page.getByRole("alert").count(), 0, "the refusal was shown as an error");
    await call(d.url, "POST", "/v1/verbs/approach/demonstrations?wait=30s",
               { label: "violation", binding: { agent: "wubble" }, trace: states(5) });
    await page.locator("figcaption", { hasText: /negative machine v\d+ \(1 trace\)/ }).waitFor({ timeout: 10000 });
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    held.abort();
    await d.stop();
  }
});

test("no Graphviz, no machine yet: a clear message, not a broken image", async () => {
  const d = await startDaemon({ env: { PATH: "/nonexistent" } });
  try {
    await setUp(d);
    await call(d.url, "POST", "/v1/verbs", { name: "fresh", roles: ["agent"] });
    const page = await openPage(browser, d.url);
    page.verbd.expect(/status of (503|404)/);  // the answers the page explains
    await page.goto(d.url + "/ui/#/verbs/approach");
    await page.getByRole("alert").filter({ hasText: "Install Graphviz" }).waitFor();
    assert.equal(await page.locator("img.machine").count(), 0);
    await page.goto(d.url + "/ui/#/verbs/fresh");
    await page.locator(".notice", { hasText: "No Verb FSM yet" }).waitFor();
    await page.locator(".notice", { hasText: "No signature yet" }).waitFor();
    assert.equal(await page.locator("img.machine").count(), 0);
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    await d.stop();
  }
});
