// Executions against a real daemon: start one from the Executions page on a
// scenario chosen by its layout preview and watch it reach its label on its
// player (the robot having moved); start a long one (the place across the room),
// watch it live (progress, the robot moving as progress events arrive) and
// cancel it. 1280×800 and 390×844. The daemon needs API keys: every request
// of the pages, the event stream too, carries the tab's key.
import { test, after, before } from "node:test";
import assert from "node:assert/strict";
import { startDaemon, launchBrowser, openPage, call, overflowsSideways, screenshot } from "./lib/harness.mjs";
import { scenariosFile, teach, uploadScenarios } from "./lib/ww2d.mjs";

const key = "s3cret-key-of-the-executions-test";
let browser;
let d;
let set;
let far;  // one layout: the place across the room, behind the robot
before(async () => {
  browser = await launchBrowser();
  d = await startDaemon({ keys: [`write ui-test ${key}`] });
  const file = scenariosFile("go", d.dir);
  await teach(d.url, "go", file, [0, 1, 2, 3], { key });
  set = await uploadScenarios(d.url, "go", file, { key });
  far = (await call(d.url, "POST", "/v1/scenarios", { name: "far", scenarios: [{ verb: "go", objects: [
    { name: "person", className: "agent", x: 21, y: 21, heading: 0.785 },
    { name: "place", className: "obstacle", x: 4, y: 4, radius: 0.5 }] }] }, { key })).id;
});

// A page whose tab holds the key (as the header's key field keeps it).
async function open(viewport) {
  const page = await openPage(browser, d.url, viewport ? { viewport } : {});
  await page.addInitScript((k) => sessionStorage.setItem("verbd.api-key", k), key);
  return page;
}
const get = (path) => call(d.url, "GET", path, undefined, { key });
after(async () => {
  await browser?.close();
  await d?.stop();
});

// Fills the start form: the set's layout `index` chosen by its preview.
async function fillForm(page, { index, iterations, kind = "Execution", scenarios = set }) {
  await page.getByLabel("Kind").selectOption({ label: kind });
  const sets = page.getByLabel("Scenario set");
  if ((await sets.inputValue()) !== String(scenarios)) {
    await sets.selectOption(String(scenarios));
    await page.locator("legend", { hasText: `Layout (` }).filter({ hasText: scenarios === far ? "in far" : "teacher" }).waitFor();
  }
  await page.getByLabel("Verb").selectOption("go");
  await page.locator(`label[for=layout-${index}] svg.room`).click();
  assert.equal(await page.getByLabel("Scenario", { exact: true }).inputValue(), String(index));
  await page.getByLabel("Iterations").fill(String(iterations));
}

test("start an execution from the page and watch it reach its label", async () => {
  const page = await open();
  await page.goto(`${d.url}/ui/#/executions`);
  await page.getByRole("heading", { name: "Executions" }).waitFor();
  await page.getByText("No executions yet").waitFor();
  await page.locator(".layout svg.room").first().waitFor();
  assert.ok(await page.locator(".layout svg.room").count() >= 2, "a preview per layout");
  await fillForm(page, { index: 1, iterations: 300 });
  await page.getByRole("button", { name: "Start" }).click();
  await page.waitForURL(/#\/play\/execution\/\d+$/);
  const id = Number(page.url().match(/(\d+)$/)[1]);
  // Live or already done: the page ends as the player with the label.
  const outcome = page.locator(".player-outcome");
  await outcome.waitFor({ timeout: 60000 });
  assert.equal(await outcome.locator(".exec-status").textContent(), "succeeded");
  assert.equal(await outcome.locator(".exec-label").textContent(), "success");
  const job = await get(`/v1/executions/${id}`);
  assert.equal(job.status, "succeeded");
  // The robot moved: its pose at the end is not its pose at the start.
  const person = page.locator("svg.room .room-agent[data-name=person]");
  await page.locator("section.player").focus();
  const first = await person.getAttribute("transform");
  await page.keyboard.press("End");
  assert.match(await page.locator(".player-readout").textContent(), new RegExp(`Step ${job.trajectory.steps.length - 1} of`));
  assert.notEqual(await person.getAttribute("transform"), first);
  // Its recognition timeline: go recognized where the robot touched the place.
  const bar = page.locator(".tl-bar[data-kind=occurrence][data-verb=go]").first();
  await bar.waitFor();
  await bar.click();
  const at = Number(await bar.getAttribute("data-from"));
  assert.match(await page.locator(".player-readout").textContent(), new RegExp(`^Step ${at} of`));
  assert.ok(job.trajectory.steps[at].state.includes("Collision(person,place)"), JSON.stringify(job.trajectory.steps[at]));
  // Listed with its link.
  await page.goto(`${d.url}/ui/#/executions`);
  const row = page.locator(`tr[data-id="${id}"]`);
  await row.waitFor();
  assert.equal(await row.locator(".exec-status").textContent(), "succeeded");
  assert.equal(await overflowsSideways(page), false, "the Executions page scrolls sideways at 1280×800");
  await row.getByRole("link").click();
  await page.waitForURL(new RegExp(`#/play/execution/${id}$`));
  await page.locator(".player-outcome").waitFor();
  assert.equal(await overflowsSideways(page), false);
  assert.deepEqual(page.verbd.problems(), []);
});

test("a teaching episode from the page ends with the robot's demonstration to label", async () => {
  const page = await open();
  await page.goto(`${d.url}/ui/#/executions`);
  await page.locator(".layout svg.room").first().waitFor();
  await fillForm(page, { index: 2, iterations: 300, kind: "Teaching episode" });
  await page.getByRole("button", { name: "Start" }).click();
  await page.waitForURL(/#\/play\/execution\/\d+$/);
  const id = Number(page.url().match(/(\d+)$/)[1]);
  const outcome = page.locator(".player-outcome");
  await outcome.waitFor({ timeout: 60000 });
  assert.equal(await outcome.locator(".exec-status").textContent(), "succeeded");
  const job = await get(`/v1/executions/${id}`);
  assert.equal(job.episode, true);
  assert.ok(job.demonstration > 0, JSON.stringify(job));
  await page.getByRole("heading", { name: `Episode ${id}` }).waitFor();
  await outcome.getByRole("link", { name: String(job.demonstration) }).click();
  await page.getByRole("heading", { name: `Demonstration ${job.demonstration}` }).waitFor();
  await page.locator("svg.room .room-agent").waitFor();  // the robot's trace is tracks: it plays
  assert.deepEqual(page.verbd.problems(), []);
});

test("watch a long execution live and cancel it", async () => {
  const page = await open();
  await page.goto(`${d.url}/ui/#/executions`);
  await page.locator(".layout svg.room").first().waitFor();
  // The place 24 m away behind the robot: dozens of actions (the job runs
  // for tens of seconds at 5000 iterations a decision; a third of a second each here).
  await fillForm(page, { index: 0, iterations: 5000, scenarios: far });
  await page.getByRole("button", { name: "Start" }).click();
  await page.waitForURL(/#\/play\/execution\/\d+$/);
  const id = Number(page.url().match(/(\d+)$/)[1]);
  const cancel = page.getByRole("button", { name: "Cancel" });
  await cancel.waitFor();
  // The robot's pose in the layout, drawn as room.js draws it.
  const layout = (await get(`/v1/scenarios/${far}`)).scenarios[0].objects.find((o) => o.name === "person");
  const start = `translate(${layout.x} ${layout.y}) rotate(${(layout.heading * 180) / Math.PI})`;
  // Actions arrive: the progress and the robot move.
  await page.locator(".exec-progress-text", { hasText: /^[1-9]\d* \/ \d+$/ }).waitFor({ timeout: 60000 });
  assert.ok(Number(await page.locator("#exec-progress").getAttribute("value")) >= 1);
  await page.waitForFunction((from) => {
    const g = document.querySelector(".player-live svg.room .room-agent[data-name=person]");
    return g && g.getAttribute("transform") !== from;
  }, start, { timeout: 60000 });
  assert.ok((await page.locator(".player-live .room-trail").first().getAttribute("points")).trim().split(/\s+/).length >= 2);
  assert.equal(await overflowsSideways(page), false, "the live execution scrolls sideways at 1280×800");
  await screenshot(page, "execution-live");
  await cancel.click();
  const outcome = page.locator(".player-outcome");
  await outcome.waitFor({ timeout: 60000 });
  assert.equal(await outcome.locator(".exec-status").textContent(), "cancelled");
  const job = await get(`/v1/executions/${id}`);
  assert.equal(job.status, "cancelled");
  assert.ok(job.progress.actions < job.progress.max_actions);
  assert.deepEqual(page.verbd.problems(), []);
});

test("the Executions page fits 390×844", async () => {
  const page = await open({ width: 390, height: 844 });
  await page.goto(`${d.url}/ui/#/executions`);
  await page.locator(".layout svg.room").first().waitFor();
  await page.locator("table[aria-label=Executions]").waitFor();
  assert.equal(await overflowsSideways(page), false, "the Executions page scrolls sideways at 390×844");
  await screenshot(page, "executions-390x844");
  assert.deepEqual(page.verbd.problems(), []);
});
