// The player against a real daemon: a WW2D teacher demonstration with
// tracks plays in the room; stepping to the contact by keyboard and slider
// shows it in the state list; the recognition timeline has go's occurrence,
// and choosing its bar (click or Enter) jumps the player to its start.
// States-only demonstrations get the states and the timeline without the
// room; a trace too long to recognize shows the problem, the player still
// works. 1280×800 and 390×844.
import { test, after, before } from "node:test";
import assert from "node:assert/strict";
import { startDaemon, launchBrowser, openPage, call, overflowsSideways, screenshot } from "./lib/harness.mjs";
import { scenariosFile, teach } from "./lib/ww2d.mjs";

let browser;
let d;
let demo;      // the demonstration played: id, frames, the contact's frame
before(async () => {
  browser = await launchBrowser();
  d = await startDaemon();
  const file = scenariosFile("go", d.dir);
  // Enough teacher demonstrations for go's machines; scenario 8 (61 frames on
  // the authors' data) is the one played.
  const ids = await teach(d.url, "go", file, [0, 1, 2, 3, 4, 6, 8]);
  const id = ids[ids.length - 1];
  const full = await call(d.url, "GET", `/v1/demonstrations/${id}?include=states`);
  const step = full.states.findIndex((s) => s.includes("Collision(person,place)"));
  assert.ok(step > 0, `no contact in demonstration ${id}: ${JSON.stringify(full.states)}`);
  demo = { id, frames: full.trace.tracks.frames.length, contact: full.step_frames[step], states: full.states, step };
});
after(async () => {
  await browser?.close();
  await d?.stop();
});

const readout = (page) => page.locator(".player-readout");
const stepShown = async (page) => Number((await readout(page).textContent()).match(/Step (\d+)/)[1]);

test("a tracks demonstration: step to the contact, see it and the timeline bar, jump by the bar", async () => {
  const page = await openPage(browser, d.url);
  await page.goto(`${d.url}/ui/#/play/demonstration/${demo.id}`);
  await page.getByRole("heading", { name: `Demonstration ${demo.id}` }).waitFor();
  await page.locator("svg.room .room-agent").waitFor();
  assert.equal(await readout(page).textContent(), `Step 0 of ${demo.frames - 1}`);
  const contact = page.locator(".state-list li", { hasText: "Collision(person,place)" });
  assert.equal(await contact.count(), 0, "the contact holds at step 0");

  // The keyboard on the player: → up to the step before the contact, then one more.
  await page.locator("section.player").focus();
  for (let i = 0; i < demo.contact - 1; ++i) await page.keyboard.press("ArrowRight");
  assert.equal(await stepShown(page), demo.contact - 1);
  assert.equal(await contact.count(), 0, "the contact holds before its step");
  await page.keyboard.press("ArrowRight");
  assert.equal(await stepShown(page), demo.contact);
  await contact.waitFor();
  assert.match(await contact.getAttribute("class"), /new/, "the contact is marked as new at its step");
  const agent = page.locator("svg.room .room-agent[data-name=person]");
  const atContact = await agent.getAttribute("transform");
  // The trail follows the agent up to the current step.
  const trail = await page.locator("svg.room .room-trail").first().getAttribute("points");
  assert.equal(trail.trim().split(/\s+/).length, demo.contact + 1);

  // The view: around what moves, or the whole room.
  const svg = page.locator("section.player svg.room");
  const zoomed = await svg.getAttribute("viewBox");
  assert.notEqual(zoomed, "-0.5 -0.5 26 26");
  const whole = page.getByRole("button", { name: "Whole room" });
  await whole.click();
  assert.equal(await whole.getAttribute("aria-pressed"), "true");
  assert.equal(await svg.getAttribute("viewBox"), "-0.5 -0.5 26 26");
  await whole.click();
  assert.equal(await svg.getAttribute("viewBox"), zoomed);

  // The slider by keyboard: End, Home, →.
  const slider = page.getByRole("slider", { name: "Step" });
  await slider.focus();
  await page.keyboard.press("End");
  assert.equal(await stepShown(page), demo.frames - 1);
  await page.keyboard.press("Home");
  assert.equal(await stepShown(page), 0);
  assert.notEqual(await agent.getAttribute("transform"), atContact, "the agent did not move");
  await slider.fill(String(demo.contact));
  assert.equal(await stepShown(page), demo.contact);
  await contact.waitFor();

  // The timeline: go's occurrence (person is the agent) as a bar from the contact.
  const bar = page.locator('.tl-bar[data-kind=occurrence][data-verb=go]').first();
  await bar.waitFor();
  assert.equal(Number(await bar.getAttribute("data-from")), demo.contact);
  assert.match(await bar.getAttribute("aria-label"), /agent=person, place=place/);
  await page.keyboard.press("Home");
  assert.equal(await stepShown(page), 0);
  await bar.click();
  assert.equal(await stepShown(page), demo.contact);
  await contact.waitFor();
  await page.evaluate(() => window.scrollTo(0, 0));
  await screenshot(page, "player");
  // Enter on a focused bar jumps too.
  await page.locator("section.player").focus();
  await page.keyboard.press("End");
  await bar.focus();
  await page.keyboard.press("Enter");
  assert.equal(await stepShown(page), demo.contact);

  // Space plays from the start to the end.
  await page.locator("section.player").focus();
  await page.keyboard.press("Home");
  await page.keyboard.press(" ");
  await page.getByRole("button", { name: "Pause" }).waitFor();
  await page.locator(".player-readout", { hasText: `Step ${demo.frames - 1} of` }).waitFor({ timeout: 30000 });
  await page.getByRole("button", { name: "Play" }).waitFor();
  assert.equal(await overflowsSideways(page), false, "the player scrolls sideways at 1280×800");
  assert.deepEqual(page.verbd.problems(), []);
});

test("at 390×844 the player fits and steps", async () => {
  const page = await openPage(browser, d.url, { viewport: { width: 390, height: 844 } });
  await page.goto(`${d.url}/ui/#/play/demonstration/${demo.id}`);
  await page.locator('.tl-bar[data-kind=occurrence]').first().waitFor();
  await page.locator("section.player").focus();
  await page.keyboard.press("End");
  assert.equal(await stepShown(page), demo.frames - 1);
  assert.equal(await overflowsSideways(page), false, "the player scrolls sideways at 390×844");
  await screenshot(page, "player-390x844");
  assert.deepEqual(page.verbd.problems(), []);
});

test("a states-only demonstration: the states and the timeline, no room", async () => {
  // The played demonstration's states, uploaded as a states trace.
  const s = await call(d.url, "POST", "/v1/verbs/go/demonstrations",
    { binding: { agent: "person", place: "place" }, trace: { states: demo.states } });
  const page = await openPage(browser, d.url);
  await page.goto(`${d.url}/ui/#/play/demonstration/${s.id}`);
  await page.locator(".state-list li").first().waitFor();
  assert.equal(await readout(page).textContent(), `Step 0 of ${demo.states.length - 1}`);
  assert.equal(await page.locator("svg.room").count(), 0);
  const bar = page.locator('.tl-bar[data-verb=go]').first();
  await bar.waitFor();
  assert.equal(Number(await bar.getAttribute("data-from")), demo.step);
  await bar.click();
  assert.equal(await stepShown(page), demo.step);
  await page.locator(".state-list li", { hasText: "Collision(person,place)" }).waitFor();
  assert.deepEqual(page.verbd.problems(), []);
});

test("a trace too long to recognize shows the problem; the player still steps", async () => {
  const small = await startDaemon({ args: ["--max-recognition-work", "20", "--max-body-bytes", "4096"] });
  try {
    await call(small.url, "POST", "/v1/verbs", { name: "go", roles: ["agent", "place"] });
    const states = [];
    for (let i = 0; i < 12; ++i) states.push(i < 10 ? ["InFrontOf(r2,home)", `Tick${i}(r2)`] : ["Collision(r2,home)"]);
    const s = await call(small.url, "POST", "/v1/verbs/go/demonstrations?wait=30s",
      { label: "success", binding: { agent: "r2", place: "home" }, trace: { states } });
    const page = await openPage(browser, small.url);
    page.verbd.expect(/422/);  // the refused recognition, on purpose
    await page.goto(`${small.url}/ui/#/play/demonstration/${s.id}`);
    const alert = page.locator(".recognition [role=alert]");
    await alert.waitFor();
    assert.match(await alert.textContent(), /max-recognition-work/);
    await page.locator(".recognition", { hasText: "too long to recognize" }).waitFor();
    await page.locator("section.player").focus();
    await page.keyboard.press("End");
    assert.equal(await stepShown(page), 10);  // 12 states, the last two alike: 11 steps
    await page.locator(".state-list li", { hasText: "Collision(r2,home)" }).waitFor();
    // States past --max-body-bytes (a small fluents upload over 1000 steps): the problem, no player.
    const big = await call(small.url, "POST", "/v1/verbs/go/demonstrations",
      { trace: { fluents: [{ p: "LongPropositionName(r2,home)", start: 0, end: 1000 }], length: 1000 } });
    await page.goto(`${small.url}/ui/#/play/demonstration/${big.id}`);
    await page.getByRole("heading", { name: `Demonstration ${big.id}` }).waitFor();
    const refused = page.locator("main > [role=alert]");
    await refused.waitFor();
    assert.match(await refused.textContent(), /max-body-bytes/);
    assert.equal(await page.locator("section.player").count(), 0);
    assert.deepEqual(page.verbd.problems(), []);
  } finally {
    await small.stop();
  }
});
