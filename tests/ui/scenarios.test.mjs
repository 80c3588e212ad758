// Scenario sets from the page against a real daemon: a YAML set in the
// teacher's format uploaded with the file picker (the authors' go.yaml, or
// a small one written here without the data), its layouts previewed as
// rooms; a JSON set typed into the text area; an invalid one's error named
// where the user sees it; both viewports.
import { test, after, before } from "node:test";
import assert from "node:assert/strict";
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { startDaemon, launchBrowser, openPage, call, overflowsSideways, screenshot } from "./lib/harness.mjs";
import { goScenarios, smallGoYaml } from "./lib/ww2d.mjs";

let browser;
before(async () => {
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
});

const SMALL_YAML = smallGoYaml([["55", "50"], ["45", "50"]]);

test("upload a YAML set with the file picker and see its layouts", async () => {
  const d = await startDaemon();
  const dir = mkdtempSync(join(tmpdir(), "verbd-ui-sc-"));
  try {
    const { file, count } = goScenarios(dir, SMALL_YAML);
    const page = await openPage(browser, d.url);
    await page.goto(d.url + "/ui/#/scenarios");
    await page.getByText("No scenario sets yet").waitFor();
    await page.getByLabel("File", { exact: true }).setInputFiles(file);
    await page.waitForFunction(() => document.getElementById("sc-text").value.length > 0);
    assert.equal(await page.getByLabel("Name", { exact: true }).inputValue(), "go");
    await page.getByLabel("Verb (YAML documents without one)").fill("go");
    await page.getByRole("button", { name: "Upload" }).click();
    await page.waitForURL(/#\/scenarios\?set=1$/);
    await page.getByRole("heading", { name: "Set 1: go" }).waitFor();
    const layouts = page.locator("li.layout");
    await layouts.first().waitFor();
    assert.equal(await layouts.count(), count);
    assert.equal(await page.locator("li.layout svg.room").count(), count);
    assert.match(await layouts.first().locator("figcaption").textContent(), /^#0 go/);
    // Each preview places the agent and the place in the room.
    assert.equal(await layouts.first().locator("svg.room g[data-name]").count(), 2);
    // The set is in the list, marked as the one shown.
    const listed = await call(d.url, "GET", "/v1/scenarios");
    assert.equal(listed.scenario_sets[0].count, count);
    await page.locator('tr[aria-current="true"]', { hasText: "go" }).waitFor();
    assert.equal(await overflowsSideways(page), false);
    await screenshot(page, "scenarios");
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    rmSync(dir, { recursive: true, force: true });
    await d.stop();
  }
});

test("a JSON set typed in; a wrong one names the field", async () => {
  const d = await startDaemon();
  try {
    const page = await openPage(browser, d.url);
    page.verbd.expect(/status of 422/);  // the wrong set, on purpose
    await page.goto(d.url + "/ui/#/scenarios");
    const set = { name: "open", scenarios: [{ verb: "go", objects: [
      { name: "person", className: "agent", x: 10, y: 10 },
      { name: "place", className: "obstacle", x: 12, y: 10, radius: 0.5 }] }] };
    await page.getByLabel("Scenarios (the file's text, or typed)").fill(JSON.stringify({ ...set, scenarios: [{ verb: "go", objects: [] }] }));
    await page.getByRole("button", { name: "Upload" }).click();
    await page.getByRole("alert").filter({ hasText: "422" }).waitFor();
    await page.getByLabel("Scenarios (the file's text, or typed)").fill(JSON.stringify(set));
    await page.getByRole("button", { name: "Upload" }).click();
    await page.getByRole("heading", { name: /^Set \d+: open$/ }).waitFor();
    assert.equal(await page.locator("li.layout").count(), 1);
    assert.match(await page.locator("li.layout figcaption").textContent(), /#0 go.*person, place/);
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    await d.stop();
  }
});

test("the scenarios page fits 1280×800 and 390×844", async () => {
  const d = await startDaemon();
  try {
    await call(d.url, "POST", "/v1/scenarios?verb=go&name=small", SMALL_YAML, { type: "application/yaml" });
    for (const [w, hgt] of [[1280, 800], [390, 844]]) {
      const page = await openPage(browser, d.url, { viewport: { width: w, height: hgt } });
      await page.goto(d.url + "/ui/#/scenarios?set=1");
      await page.locator("li.layout svg.room").first().waitFor();
      assert.equal(await overflowsSideways(page), false, `the scenarios page scrolls sideways at ${w}×${hgt}`);
      await screenshot(page, `scenarios-${w}x${hgt}`);
      assert.deepEqual(page.verbd.problems(), []);
      await page.context().close();
    }
  } finally {
    await d.stop();
  }
});
