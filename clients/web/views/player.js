// The player: #/play/demonstration/:id and #/play/execution/:id.
//
// A demonstration with a tracks trace, or an execution's trajectory, plays
// in the room (room.js): agents as oriented circles with their trails up to
// the current step, places and waypoints as rings. Beside it the relational
// state at the current step; under it the recognition timeline
// (timeline.js: POST /v1/recognize on the trace's states). States-only
// demonstrations get the state list and the timeline without the room.
//
// A queued or running execution is watched live over its events (the robot
// moving as progress events arrive, the progress, the status, the label,
// a Cancel button); once it is finished the same page plays its trajectory.
//
// Keys when the player has focus: ← → one step, Home / End, Space play/pause
// (the slider itself takes ← → Home End too).
import { h, replace, seconds } from "../dom.js";
import { get, post, events, seg, ApiError } from "../api.js";
import { Room, boxOf } from "../room.js";
import { Timeline, bindingText } from "../timeline.js";
import { showError } from "../app.js";

const STEP_MS = 150;  // a WW2D step: 10 Box2D steps of 15 ms
const kTrailPoints = 2000;
const FINAL = new Set(["succeeded", "failed", "cancelled", "interrupted"]);

export async function render(root, params, ctx) {
  if (ctx.kind === "execution") return renderExecution(root, params.id, ctx);
  return renderDemonstration(root, params.id, ctx);
}

// ---- demonstrations -------------------------------------------------------

async function renderDemonstration(root, id, ctx) {
  replace(root, h("h1", {}, `Demonstration ${id}`), h("p", { class: "muted" }, "Loading…"));
  // The states are refused (422 too-much-work) past the size of the largest
  // body: then only the trace as uploaded, the problem said.
  let d;
  let refused = null;
  try {
    d = await get(`/v1/demonstrations/${seg(id)}?include=states`, { signal: ctx.signal });
  } catch (e) {
    if (!(e instanceof ApiError && /too-much-work$/.test(e.type))) throw e;
    refused = e;
    d = await get(`/v1/demonstrations/${seg(id)}`, { signal: ctx.signal });
  }
  const states = d.states ?? [];
  const tracks = d.trace?.tracks;
  const meta = h("p", { class: "player-meta" },
    "Verb ", h("a", { href: `#/verbs/${seg(d.verb)}` }, d.verb), " · ",
    `${d.source} · label `, h("strong", { class: d.label ?? "muted" }, d.label ?? "none"),
    bindingText(d.binding) ? ` · ${bindingText(d.binding)}` : "",
    ` · ${d.trace_format}, ${d.steps} step${d.steps === 1 ? "" : "s"}`);
  replace(root, h("h1", {}, `Demonstration ${d.id}`), meta);
  if (refused) {
    showError(root, refused);
    root.append(h("p", { class: "muted" }, "This trace is too large to show its states or recognize it here."));
    if (!tracks) return null;
    const names = tracks.objects.map((o) => o.name);
    return mountPlayer(root, ctx, {
      objects: tracks.objects,
      frames: tracks.frames.length,
      poseAt: (f) => tracks.frames[f].map((p, i) => ({ name: names[i], x: p.x, y: p.y, heading: p.heading ?? 0 })),
      stateAt: null,
      recognition: null,
    });
  }
  if (tracks && d.step_frames) {
    // Frames are the axis; a recognition step is the run of frames it stands for.
    const stepOfFrame = new Array(tracks.frames.length);
    let k = 0;
    for (let f = 0; f < tracks.frames.length; ++f) {
      while (k + 1 < d.step_frames.length && d.step_frames[k + 1] <= f) ++k;
      stepOfFrame[f] = k;
    }
    const names = tracks.objects.map((o) => o.name);
    return mountPlayer(root, ctx, {
      objects: tracks.objects,
      frames: tracks.frames.length,
      poseAt: (f) => tracks.frames[f].map((p, i) => ({ name: names[i], x: p.x, y: p.y, heading: p.heading ?? 0 })),
      stateAt: (f) => states[stepOfFrame[f]] ?? [],
      recognition: { states, frameOfStep: (s) => d.step_frames[Math.min(s, d.step_frames.length - 1)] },
    });
  }
  if (tracks) root.append(h("p", { class: "muted" }, "The frames no longer match the stored states: only the states are shown."));
  return mountPlayer(root, ctx, {
    objects: null,
    frames: states.length,
    stateAt: (f) => states[f] ?? [],
    recognition: { states, frameOfStep: (s) => s },
  });
}

// ---- executions -----------------------------------------------------------

async function renderExecution(root, id, ctx) {
  replace(root, h("h1", {}, `Execution ${id}`), h("p", { class: "muted" }, "Loading…"));
  const ex = await get(`/v1/executions/${seg(id)}`, { signal: ctx.signal });
  if (!FINAL.has(ex.status)) return watch(root, ex, ctx);
  return playExecution(root, ex, ctx);
}

function executionMeta(ex) {
  return h("p", { class: "player-meta" },
    ex.episode ? "Teaching episode of " : "Execution of ", h("a", { href: `#/verbs/${seg(ex.verb)}` }, ex.verb),
    ` · scenario set ${ex.scenario} #${ex.index} · ${ex.planner ?? "?"}`,
    bindingText(ex.binding) ? ` · ${bindingText(ex.binding)}` : "");
}

function outcome(ex) {
  return h("p", { class: "player-outcome", "data-status": ex.status },
    "Status ", h("strong", { class: "exec-status" }, ex.status),
    " · label ", h("strong", { class: `exec-label ${ex.label ?? "muted"}` }, ex.label ?? "none"),
    ex.decided_step !== null && ex.decided_step !== undefined ? ` · decided at step ${ex.decided_step}` : "",
    ` · ${ex.progress?.actions ?? 0} action${ex.progress?.actions === 1 ? "" : "s"}`,
    ex.planning_seconds !== null && ex.planning_seconds !== undefined ? ` · planning ${seconds(ex.planning_seconds)}` : "",
    ex.episode && ex.demonstration ? h("span", {}, " · robot demonstration ",
      h("a", { href: `#/play/demonstration/${seg(ex.demonstration)}` }, String(ex.demonstration))) : "",
    ex.error ? h("span", { class: "error" }, ` · ${ex.error}`) : "");
}

function playExecution(root, ex, ctx) {
  replace(root, h("h1", {}, `${ex.episode ? "Episode" : "Execution"} ${ex.id}`), executionMeta(ex), outcome(ex));
  const traj = ex.trajectory;
  if (!traj?.steps?.length) {
    root.append(h("p", { class: "muted" }, "This job left no trajectory."));
    return null;
  }
  const states = traj.steps.map((s) => s.state ?? []);
  // The daemon collapses consecutive identical states: recognition step r is
  // the run of steps starting at firsts[r].
  const firsts = runStarts(states);
  return mountPlayer(root, ctx, {
    objects: traj.objects,
    frames: traj.steps.length,
    poseAt: (f) => traj.steps[f].objects,
    stateAt: (f) => states[f],
    actionAt: (f) => (f > 0 ? traj.steps[f].action : null),
    recognition: { states, frameOfStep: (r) => firsts[Math.min(r, firsts.length - 1)], steps: firsts.length },
  });
}

// The first index of each run of identical consecutive states.
function runStarts(states) {
  const key = (s) => [...s].sort().join("\n");
  const out = [];
  let last = null;
  states.forEach((s, i) => {
    const k = key(s);
    if (k !== last) out.push(i);
    last = k;
  });
  return out;
}

// A queued or running job, live: its layout, then each progress event's poses.
async function watch(root, ex, ctx) {
  const id = ex.id;
  const progress = h("progress", { max: ex.progress?.max_actions ?? 1, value: 0, id: "exec-progress" });
  const progressText = h("span", { class: "exec-progress-text" }, "");
  const statusEl = h("strong", { class: "exec-status" }, ex.status);
  const note = h("span", { class: "muted" }, "");
  const cancel = h("button", { type: "button", class: "danger" }, "Cancel");
  const problems = h("div", {});
  const stage = h("div", { class: "player-live" });
  replace(root, h("h1", {}, `${ex.episode ? "Episode" : "Execution"} ${id}`), executionMeta(ex),
    h("div", { class: "live-bar", role: "group", "aria-label": "Live execution" },
      h("span", {}, "Status ", statusEl, " "), note,
      h("label", { for: "exec-progress" }, "Actions"), progress, progressText, cancel),
    problems, stage);
  cancel.addEventListener("click", async () => {
    cancel.disabled = true;
    cancel.textContent = "Cancelling…";
    try {
      await post(`/v1/executions/${seg(id)}:cancel`, undefined, { signal: ctx.signal });
    } catch (e) {
      if (!(e instanceof ApiError && e.status === 409)) showError(problems, e);  // 409: it finished meanwhile
      cancel.disabled = false;
      cancel.textContent = "Cancel";
    }
  });
  const setProgress = (done, max) => {
    if (max) progress.max = max;
    progress.value = done;
    progressText.textContent = `${done} / ${max ?? "?"}`;
  };
  setProgress(ex.progress?.actions ?? 0, ex.progress?.max_actions);

  // The layout the job runs on.
  let room = null;
  let view = null;  // grows to hold every pose seen
  const trails = {};
  const agents = new Set();
  try {
    const set = await get(`/v1/scenarios/${seg(ex.scenario)}`, { signal: ctx.signal });
    const scenario = set.scenarios?.[ex.index];
    if (scenario) {
      room = new Room(scenario.objects, { width: 420, label: `The room of execution ${id}` });
      for (const o of scenario.objects) if (o.className === "agent") agents.add(o.name);
      stage.append(room.svg);
      room.show(scenario.objects);
      view = boxOf(scenario.objects);
      room.zoom(view, { margin: 3 });
      for (const o of scenario.objects) if (agents.has(o.name)) trails[o.name] = [{ x: o.x, y: o.y }];
    }
  } catch (e) {
    if (ctx.signal.aborted) return null;
    showError(problems, e);
  }

  let final = null;
  try {
    await events(`/v1/executions/${seg(id)}/events`, (ev) => {
      const data = ev.data ?? {};
      if (ev.event === "started") {
        statusEl.textContent = "running";
      } else if (ev.event === "progress") {
        statusEl.textContent = "running";
        if (data.waiting) {
          note.textContent = " waiting for the model ";
          return;
        }
        note.textContent = data.action ? ` last action ${data.action} ` : "";
        setProgress(data.actions, data.max_actions);
        if (room && Array.isArray(data.objects)) {
          for (const p of data.objects) if (agents.has(p.name)) (trails[p.name] ??= []).push({ x: p.x, y: p.y });
          room.show(data.objects, trails);
          const grown = boxOf([...data.objects, { x: view.x0, y: view.y0, radius: 0 }, { x: view.x1, y: view.y1, radius: 0 }]);
          if (grown.x0 < view.x0 || grown.y0 < view.y0 || grown.x1 > view.x1 || grown.y1 > view.y1) {
            view = grown;
            room.zoom(view, { margin: 3 });
          }
        }
      } else if (FINAL.has(ev.event)) {
        final = data;
        statusEl.textContent = ev.event;
      }
    }, { signal: ctx.signal });
  } catch (e) {
    if (ctx.signal.aborted) return null;
    if (!(e instanceof ApiError && e.status === 410)) {
      showError(problems, e);
      return null;
    }
  }
  if (ctx.signal.aborted) return null;
  // Finished: the same page becomes the player of its trajectory.
  const done = final?.trajectory ? final : await get(`/v1/executions/${seg(id)}`, { signal: ctx.signal });
  return playExecution(root, done, ctx);
}

// ---- the player -----------------------------------------------------------

// model: {objects (null: no room), frames, poseAt(f)?, stateAt(f) (null: no
//         state list), actionAt(f)?, recognition (null: no timeline):
//         {states, frameOfStep(step), steps?}}. Returns the cleanup (pauses).
function mountPlayer(root, ctx, model) {
  const n = model.frames;
  let frame = 0;
  let timer = null;
  const last = Math.max(n - 1, 0);

  const slider = h("input", { type: "range", id: "player-step", min: 0, max: last, step: 1, value: 0,
                              "aria-valuetext": "" });
  const readout = h("output", { for: "player-step", class: "player-readout", "aria-live": "off" });
  const play = h("button", { type: "button", class: "player-play" }, "Play");
  const speed = h("select", { id: "player-speed" },
    [1, 2, 4, 8].map((x) => h("option", { value: String(x), selected: x === 2 }, `${x}×`)));
  const stateList = h("ul", { class: "state-list", "aria-label": "Propositions at this step" });
  const stateHead = h("h2", { id: "state-head" }, "State");

  let room = null;
  let trailsOf = null;
  let zoomButton = null;
  if (model.objects) {
    room = new Room(model.objects, { width: 420, label: "The room at the current step" });
    const agents = model.objects.filter((o) => o.className === "agent").map((o) => o.name);
    // Each agent's positions over all frames, sliced up to the current one.
    const paths = Object.fromEntries(agents.map((a) => [a, []]));
    for (let f = 0; f < n; ++f) {
      for (const p of model.poseAt(f)) if (paths[p.name]) paths[p.name].push({ x: p.x, y: p.y });
    }
    // At most about kTrailPoints points a trail (every k-th frame, and the current one).
    trailsOf = (f) => Object.fromEntries(agents.map((a) => {
      const k = Math.ceil((f + 1) / kTrailPoints);
      const t = k === 1 ? paths[a].slice(0, f + 1) : paths[a].filter((_, i) => i <= f && i % k === 0);
      if (k > 1 && f % k) t.push(paths[a][f]);
      return [a, t];
    }));
    // The view: the square around everything that moves and stands, or the whole room.
    const radius = Object.fromEntries(model.objects.map((o) => [o.name, o.radius ?? (o.className === "agent" ? 0.25 : 0.5)]));
    const box = boxOf((function* () {
      for (let f = 0; f < n; ++f) for (const p of model.poseAt(f)) yield { ...p, radius: radius[p.name] };
    })());
    let whole = false;
    zoomButton = h("button", { type: "button", class: "player-zoom", "aria-pressed": "false" }, "Whole room");
    zoomButton.addEventListener("click", () => {
      whole = !whole;
      zoomButton.setAttribute("aria-pressed", String(whole));
      room.zoom(whole ? null : box);
    });
    room.zoom(box);
  }

  let timeline = null;
  const show = (f) => {
    frame = Math.min(Math.max(0, f), last);
    slider.value = String(frame);
    const action = model.actionAt?.(frame);
    const text = `Step ${frame} of ${last}${action ? ` · action ${action}` : ""}`;
    readout.textContent = text;
    slider.setAttribute("aria-valuetext", text);
    if (room) room.show(model.poseAt(frame), trailsOf(frame));
    if (!model.stateAt) {
      timeline?.setFrame(frame);
      return;
    }
    const state = [...model.stateAt(frame)].sort();
    const before = new Set(frame > 0 ? model.stateAt(frame - 1) : []);
    stateHead.textContent = `State at step ${frame}`;
    const fresh = (p) => frame > 0 && !before.has(p);  // became true at this step
    replace(stateList, state.length
      ? state.map((p) => h("li", { class: fresh(p) ? "new" : "" }, p, fresh(p) ? h("span", { class: "sr-only" }, " (new)") : ""))
      : h("li", { class: "muted" }, "nothing holds"));
    timeline?.setFrame(frame);
  };
  const pause = () => {
    if (timer) clearInterval(timer);
    timer = null;
    play.textContent = "Play";
  };
  const start = () => {
    if (frame >= last) show(0);
    play.textContent = "Pause";
    timer = setInterval(() => {
      if (frame >= last) return pause();
      show(frame + 1);
    }, STEP_MS / Number(speed.value));
  };
  const toggle = () => (timer ? pause() : start());
  play.addEventListener("click", toggle);
  speed.addEventListener("change", () => {
    if (timer) {
      pause();
      start();
    }
  });
  slider.addEventListener("input", () => {
    pause();
    show(Number(slider.value));
  });

  const player = h("section", { class: "player", tabindex: "0", "aria-label": "Player (← → step, Home End, Space play/pause)" },
    h("div", { class: room ? "player-grid" : "player-grid no-room" },
      room ? h("div", { class: "player-room" }, room.svg) : null,
      model.stateAt ? h("aside", { class: "player-state", "aria-labelledby": "state-head" }, stateHead, stateList) : null),
    h("div", { class: "player-controls" },
      play,
      h("label", { for: "player-step", class: "sr-only" }, "Step"),
      slider, readout,
      h("label", { for: "player-speed" }, "Speed"), speed, zoomButton));
  player.addEventListener("keydown", (ev) => {
    const t = ev.target;
    const tag = t.tagName;
    if (tag === "SELECT") return;
    if (tag === "BUTTON" && (ev.key === " " || ev.key === "Enter")) return;
    if (tag === "INPUT" && ev.key !== " ") return;  // the slider steps itself
    const moves = { ArrowLeft: () => show(frame - 1), ArrowRight: () => show(frame + 1), Home: () => show(0), End: () => show(last) };
    if (moves[ev.key]) {
      pause();
      moves[ev.key]();
    } else if (ev.key === " ") {
      toggle();
    } else {
      return;
    }
    ev.preventDefault();
  });

  const tlSection = h("section", { class: "recognition", "aria-labelledby": "recognition-head" },
    h("h2", { id: "recognition-head" }, "Recognition"), h("p", { class: "muted tl-status" }, "Recognizing…"));
  root.append(player);
  show(0);
  if (!model.recognition) return pause;
  root.append(tlSection);

  (async () => {
    const { states, frameOfStep, steps } = model.recognition;
    try {
      const answer = await post("/v1/recognize", { trace: { states } }, { signal: ctx.signal });
      timeline = new Timeline(answer, {
        frames: n, frameOfStep, steps: steps ?? answer.steps,
        onJump: (f) => {
          pause();
          show(f);
        },
      });
      replace(tlSection, h("h2", { id: "recognition-head" }, "Recognition"),
        h("p", { class: "muted" }, `${answer.bindings_searched} verb-binding pair${answer.bindings_searched === 1 ? "" : "s"} searched over ${answer.steps} step${answer.steps === 1 ? "" : "s"}.`),
        timeline.el);
      timeline.setFrame(frame);
    } catch (e) {
      if (ctx.signal.aborted) return;
      replace(tlSection, h("h2", { id: "recognition-head" }, "Recognition"));
      showError(tlSection, e);
      const hint = !(e instanceof ApiError) ? ""
        : /too-much-work$/.test(e.type) ? "This trace is too long to recognize within the server's limits: no timeline. The player still works."
        : e.status === 409 ? "Recognition needs a verb with a Verb FSM: label a demonstration success."
        : "";
      if (hint) tlSection.append(h("p", { class: "muted tl-status" }, hint));
    }
  })();

  return pause;
}
