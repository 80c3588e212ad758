// The learning curve on a verb's page against a real daemon: three teaching
// episodes of go run through the API as clients/curl/teach.sh does (the
// episode, the validator's label of the robot's trace, the teacher's own
// demonstration of the scenario from `verbd simulate --teacher`), while the
// page, open all along, polls the episodes and draws one more mark as each
// finishes, with the label the API gives it.
import { test, after, before } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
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

test("three teaching episodes draw a learning curve that grows as each finishes", async () => {
  const d = await startDaemon();
  const dir = mkdtempSync(join(tmpdir(), "verbd-ui-teach-"));
  try {
    const { file, text } = goScenarios(dir, smallGoYaml([["55", "50"], ["45", "50"], ["50", "55"]], 3));
    await call(d.url, "POST", "/v1/verbs", { name: "go", roles: ["agent", "place"] });
    const set = await call(d.url, "POST", "/v1/scenarios?verb=go&name=go-teacher", text, { type: "application/yaml" });
    const page = await openPage(browser, d.url);
    page.verbd.expect(/status of 404/);  // no machine and no signature before the first label
    await page.goto(d.url + "/ui/#/verbs/go");
    await page.locator("#episodes-summary", { hasText: "No teaching episodes of go yet" }).waitFor();
    const marks = page.locator("svg.curve g.curve-point");
    assert.equal(await marks.count(), 0);

    const labels = [];
    for (let index = 0; index < 3; ++index) {
      // (1) The robot performs go with the model so far.
      const job = await call(d.url, "POST", "/v1/verbs/go/episodes",
                             { scenario: set.id, index, planner: "uct", iterations: 100, seed: 1 });
      // The page sees it finish: one more mark, no longer pending.
      const mark = page.locator(`svg.curve g.curve-point[data-episode="${index + 1}"]:not([data-label="pending"])`);
      await mark.waitFor({ timeout: 45000 });
      assert.equal(await marks.count(), index + 1);
      const ep = await call(d.url, "GET", `/v1/executions/${job.id}`);
      assert.equal(ep.status, "succeeded", JSON.stringify(ep.error ?? ep.status));
      assert.equal(await mark.getAttribute("data-label"), ep.label);
      labels.push(ep.label);
      // (2) The validator labels the robot's trace; (3) the teacher's demonstration.
      await call(d.url, "PUT", `/v1/demonstrations/${ep.demonstration}/label?auto=true&wait=30s`);
      const teacher = execFileSync(process.env.VERBD_BIN, ["simulate", "--scenarios", file, "--index", String(index),
        "--teacher", "--verb", "go", "--demonstration", "--scenario-ref", `scenarios/${set.id}#${index}`], { encoding: "utf8" });
      if (JSON.parse(teacher).label === "success") {
        await call(d.url, "POST", "/v1/verbs/go/demonstrations?wait=30s", teacher);
      }
    }
    // Three marks, one per episode in order, each with its label and planning time.
    assert.deepEqual(await marks.evaluateAll((els) => els.map((e) => e.dataset.label)), labels);
    const listed = await call(d.url, "GET", "/v1/verbs/go/episodes");
    assert.equal(listed.episodes.length, 3);
    for (const [i, e] of listed.episodes.entries()) {
      assert.equal(typeof e.planning_seconds, "number");
      assert.match(await marks.nth(i).locator("title").textContent(), new RegExp(`^Episode ${i + 1} \\(execution ${e.id}\\): ${e.label}, `));
    }
    await page.locator("#episodes-summary", { hasText: "3 episodes, 3 finished" }).waitFor();
    // The rest of the page followed: the trainer's builds (model-ready events)
    // brought the models and the machines, the episodes the robot's demonstrations.
    await page.locator("dl.facts", { hasText: /signature v\d+/ }).waitFor();
    await page.locator("img.machine").waitFor();
    await page.locator("table.demos tbody tr[data-demo]").first().waitFor();
    // The table beside it says what the teacher made of each robot trace.
    await page.locator("table.episodes tbody tr").nth(2).filter({ hasText: /\((success|violation|neither)\)$/ }).waitFor();
    assert.equal(await page.locator("table.episodes tbody tr").count(), 3);
    for (const w of [1280, 390]) {
      await page.setViewportSize({ width: w, height: w === 390 ? 844 : 800 });
      assert.equal(await overflowsSideways(page), false, `the curve scrolls sideways at width ${w}`);
    }
    await page.setViewportSize({ width: 1280, height: 800 });
    await page.locator("svg.curve").scrollIntoViewIfNeeded();
    await screenshot(page, "teaching-curve");
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    rmSync(dir, { recursive: true, force: true });
    await d.stop();
  }
});
