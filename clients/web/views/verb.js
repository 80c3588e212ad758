// A verb's page: its facts, its positive and negative Verb FSMs drawn by
// the daemon's Graphviz (the SVG route, shown as an <img>), the heaviest
// tokens of its signature, its demonstrations (paged; filtered by label and
// source; relabel; delete after a confirmation; each playable) and its
// teaching episodes as a learning curve, polled while any is unfinished.
// The facts, machines and signature follow the trainer's builds (SSE
// model-ready events); the demonstrations follow the episodes.
import { h, replace, seconds } from "../dom.js";
import { get, put, del, blobUrl, events, seg, ApiError } from "../api.js";
import { showError } from "../app.js";
import { labelCounts, modelVersions, trainingState, LABELS } from "../verb_facts.js";
import { curve, finished } from "../curve.js";
import { fetchAll, timestamp } from "../lists.js";

const PAGE_SIZE = 20;
const POLL_BUSY_MS = 2000;  // while an episode is queued or running
const POLL_IDLE_MS = 6000;  // otherwise, to see new episodes start

export async function render(root, params, ctx) {
  const verb = params.verb;
  const base = `/v1/verbs/${seg(verb)}`;
  const v = await get(base, { signal: ctx.signal });
  const facts = h("dl", { class: "facts" });
  const showFacts = (x) =>
    replace(facts,
      h("dt", {}, "Roles"), h("dd", {}, x.roles.join(", ") || "none"),
      h("dt", {}, "Demonstrations"), h("dd", {}, labelCounts(x)),
      h("dt", {}, "Models"), h("dd", {}, modelVersions(x.models)),
      h("dt", {}, "Training"), h("dd", {}, trainingState(x.training)));
  showFacts(v);
  const refreshFacts = async () => {
    try {
      showFacts(await get(base, { signal: ctx.signal }));
    } catch (e) {
      if (!ctx.signal.aborted) showError(facts, e);
    }
  };

  const machines = h("section", { "aria-labelledby": "h-machines", class: "machines" });
  const tokens = h("section", { "aria-labelledby": "h-tokens" });
  const demos = h("section", { "aria-labelledby": "h-demos" });
  const episodes = h("section", { "aria-labelledby": "h-episodes" });
  replace(root,
    h("p", { class: "crumbs" }, h("a", { href: "#/verbs" }, "Verbs"), " / "),
    h("h1", {}, verb), facts, machines, tokens, demos, episodes);

  const timers = new Set();
  const cleanup = () => {
    dropDrawing(shownMachines);
    timers.forEach((t) => clearTimeout(t));
  };
  const later = (fn, ms) => {
    const t = setTimeout(() => {
      timers.delete(t);
      if (!ctx.signal.aborted) fn();
    }, ms);
    timers.add(t);
  };

  // Each section loads on its own: one failing leaves the others.
  // What each section shows, kept across reloads: a section redraws only
  // when its model's version moved; the token count input stays.
  const shownMachines = { version: null, url: null, full: false };
  const shownTokens = { version: null, parts: null };
  const models = async () => {
    await Promise.all([drawMachines(machines, base, verb, ctx, shownMachines),
                       heaviestTokens(tokens, base, ctx, shownTokens)]);
  };
  const changed = async () => {
    await refreshFacts();
    await models();
  };
  models();
  const reloadDemos = demonstrations(demos, base, verb, ctx, changed);
  // An episode that finishes adds a robot demonstration; a label changes one.
  teaching(episodes, base, verb, ctx, later, () => {
    refreshFacts();
    reloadDemos();
  });
  // Each build of the verb's models (the trainer's model-ready events):
  // the facts, the machines and the signature again.
  let trained = v.training?.trained_through ?? 0;
  events(`${base}/model/events`, (ev) => {
    if (ev.event !== "model-ready" || typeof ev.data !== "object" || ev.data.trained_through === trained) return;
    trained = ev.data.trained_through;
    changed();
  }, { signal: ctx.signal }).catch((e) => {
    if (!ctx.signal.aborted) showError(facts, e);
  });
  return cleanup;
}

// Revokes the object URL of the drawing shown (it is replaced or goes).
function dropDrawing(shown) {
  if (shown.url) URL.revokeObjectURL(shown.url);
  shown.url = null;
}

// The machine pair as an image (one object URL alive: the drawing shown),
// fitted to the width or at full size in the page, scrolled sideways.
// 404: no machine yet; 503: no Graphviz.
async function drawMachines(section, base, verb, ctx, shown) {
  if (!section.firstChild) {
    replace(section, h("h2", { id: "h-machines" }, "Verb FSMs"), h("p", { class: "muted" }, "Drawing the machines…"));
  }
  let model;
  try {
    model = await get(`${base}/model?kind=vfsm`, { signal: ctx.signal });
  } catch (e) {
    if (ctx.signal.aborted) return;
    shown.version = null;
    replace(section, h("h2", { id: "h-machines" }, "Verb FSMs"));
    dropDrawing(shown);
    if (e instanceof ApiError && e.status === 404) {
      section.append(h("p", { class: "notice" }, "No Verb FSM yet: label a demonstration of ", verb, " success or violation and the trainer builds one."));
    } else showError(section, e);
    return;
  }
  const traces = (n) => `${n} ${n === 1 ? "trace" : "traces"}`;
  const caption = h("figcaption", {},
    `Positive machine v${model.positive.version} (${traces(model.positive.traces ?? model.positive.trained_on.length)})`,
    ` and negative machine v${model.negative.version} (${traces(model.negative.trained_on.length)})`,
    model.pending ? "; training pending" : "");
  if (shown.version === model.version) return;  // drawn already
  let url;
  try {
    url = await blobUrl(`${base}/model?kind=vfsm&format=svg`, { signal: ctx.signal });
  } catch (e) {
    if (ctx.signal.aborted) return;
    replace(section, h("h2", { id: "h-machines" }, "Verb FSMs"), caption);
    dropDrawing(shown);
    if (e instanceof ApiError && e.status === 503) {
      section.append(h("p", { class: "notice", role: "alert" },
        "The daemon cannot draw the machines: ", e.detail || e.title,
        ". Install Graphviz (the graphviz package) where verbd runs; the machines as JSON or DOT are still at ",
        h("code", {}, `${base}/model?kind=vfsm&format=dot`), "."));
    } else showError(section, e);
    return;
  }
  const img = h("img", { src: url, class: "machine", alt: `The Verb FSMs of ${verb}: the positive machine and the negative machine` });
  const wrap = h("div", { class: "machine-wrap" }, img);
  const full = h("button", { type: "button", class: "machine-size" }, "Full size");
  const size = (on) => {
    shown.full = on;  // kept for the next build's drawing
    wrap.classList.toggle("full", on);
    full.setAttribute("aria-pressed", String(on));
  };
  size(Boolean(shown.full));
  full.addEventListener("click", () => size(!shown.full));
  replace(section, h("h2", { id: "h-machines" }, "Verb FSMs"),
    h("figure", {}, wrap, caption, h("p", { class: "controls" }, full)));
  dropDrawing(shown);  // the previous drawing's URL, now that its image is gone
  shown.url = url;
  shown.version = model.version;
}

// The N heaviest tokens of the signature (N chosen by the user). The input
// stays across reloads (a new build redraws the table under it); `shown`
// keeps the signature version drawn.
async function heaviestTokens(section, base, ctx, shown) {
  if (!section.firstChild) {
    replace(section, h("h2", { id: "h-tokens" }, "Signature"), h("p", { class: "muted" }, "Loading the signature…"));
  }
  let model;
  try {
    model = await get(`${base}/model?kind=signature`, { signal: ctx.signal });
  } catch (e) {
    if (ctx.signal.aborted) return;
    shown.version = null;
    shown.parts = null;
    replace(section, h("h2", { id: "h-tokens" }, "Signature"));
    if (e instanceof ApiError && e.status === 404) {
      section.append(h("p", { class: "notice" }, "No signature yet: it is trained on the demonstrations labelled success."));
    } else showError(section, e);
    return;
  }
  if (shown.version === model.version && shown.parts) return;  // shown already
  shown.version = model.version;
  if (!shown.parts) {
    const count = h("input", { id: "token-count", type: "number", min: 1, value: 10 });
    const parts = { count, note: h("p", { class: "muted", id: "token-note" }), body: h("tbody", {}), show: () => {} };
    count.addEventListener("change", () => parts.show());
    shown.parts = parts;
    replace(section, h("h2", { id: "h-tokens" }, "Signature"),
      h("p", { class: "controls" }, h("label", { for: "token-count" }, "Heaviest tokens shown "), count),
      parts.note,
      h("div", { class: "table-wrap" },
        h("table", { class: "stack tokens", "aria-label": "Heaviest tokens" },
          h("thead", {}, h("tr", {}, h("th", {}, "#"), h("th", {}, "Token (p relation q)"), h("th", {}, "Weight"))),
          parts.body)));
  }
  const { count, note, body } = shown.parts;
  const all = [...(model.model?.tokens ?? [])].sort((a, b) => b.weight - a.weight);
  count.max = String(Math.max(1, all.length));
  shown.parts.show = () => {
    const n = Math.max(1, Math.min(all.length, Number(count.value) || 10));
    const heaviest = all[0]?.weight || 1;
    replace(note, `The ${Math.min(n, all.length)} heaviest of ${all.length} tokens (signature v${model.version}, trained on ${model.trained_on.length} demonstrations).`);
    replace(body, all.slice(0, n).map((t, i) => {
      const bar = h("span", { class: "weight-bar" });
      bar.style.width = `${Math.max(2, (100 * t.weight) / heaviest)}%`;
      return h("tr", {},
        h("td", { "data-th": "#" }, String(i + 1)),
        h("td", { "data-th": "Token" }, h("code", {}, t.p), ` ${t.rel} `, h("code", {}, t.q)),
        h("td", { "data-th": "Weight", class: "weight" }, h("span", { class: "weight-num" }, String(Math.round(t.weight * 100) / 100)), bar));
    }));
  };
  shown.parts.show();
}

// The demonstrations, a page at a time, filtered by label and source.
function demonstrations(section, base, verb, ctx, changed) {
  const label = h("select", { id: "demo-label" },
    h("option", { value: "" }, "any label"), LABELS.map((l) => h("option", { value: l }, l)));
  const source = h("select", { id: "demo-source" },
    h("option", { value: "" }, "any source"), h("option", { value: "teacher" }, "teacher"), h("option", { value: "robot" }, "robot"));
  const list = h("div", { class: "demo-list" });
  const pager = h("p", { class: "pager" });
  const stack = [];  // tokens of the pages before this one
  let token = null;
  replace(section, h("h2", { id: "h-demos" }, "Demonstrations"),
    h("form", { class: "filters", onsubmit: (e) => e.preventDefault() },
      h("label", { for: "demo-label" }, "Label "), label, " ",
      h("label", { for: "demo-source" }, "Source "), source),
    list, pager);

  // Loads overlap (a filter change, the pager, the episodes' reload): only
  // the latest one's answer is shown, whatever order the answers come in.
  let generation = 0;
  const load = async () => {
    const mine = ++generation;
    replace(list, h("p", { class: "muted" }, "Loading…"));
    replace(pager);
    const q = new URLSearchParams({ page_size: String(PAGE_SIZE) });
    if (token) q.set("page_token", token);
    if (label.value) q.set("label", label.value);
    if (source.value) q.set("source", source.value);
    let page;
    try {
      page = await get(`${base}/demonstrations?${q}`, { signal: ctx.signal });
    } catch (e) {
      if (mine !== generation) return;
      if (!ctx.signal.aborted) {
        replace(list);
        showError(list, e);
      }
      return;
    }
    if (mine !== generation) return;  // a later load is under way or shown
    if (!page.demonstrations.length) {
      replace(list, h("p", { class: "muted" }, stack.length ? "No more demonstrations." : "No demonstrations match."));
    } else {
      replace(list, h("div", { class: "table-wrap" },
        h("table", { class: "stack demos", "aria-label": "Demonstrations" },
          h("thead", {}, h("tr", {}, ["Id", "Label", "Source", "Binding", "Steps", "Created", ""].map((t) => h("th", {}, t)))),
          h("tbody", {}, page.demonstrations.map(row)))));
    }
    if (stack.length) {
      pager.append(h("button", { type: "button", onclick: () => { token = stack.pop(); load(); } }, "Previous page"), " ");
    }
    if (page.next_page_token) {
      const next = page.next_page_token;
      pager.append(h("button", { type: "button", onclick: () => { stack.push(token); token = next; load(); } }, "Next page"));
    }
  };

  const row = (d) => {
    const tr = h("tr", { "data-demo": d.id });
    const choose = h("select", { "aria-label": `Label of demonstration ${d.id}` },
      ["success", "violation", "neither"].map((l) => h("option", { value: l, selected: d.label === l }, l)),
      h("option", { value: "", selected: d.label === null }, "unlabelled"));
    const state = h("span", { class: "row-state", role: "status" });
    choose.addEventListener("change", async () => {
      choose.disabled = true;
      replace(state, "saving…");
      try {
        const r = await put(`/v1/demonstrations/${d.id}/label`, { label: choose.value || null }, { signal: ctx.signal });
        d.label = r.label;
        replace(state, "saved");
        tr.dataset.label = r.label ?? "unlabelled";
        changed();
      } catch (e) {
        if (ctx.signal.aborted) return;
        replace(state);
        choose.value = d.label ?? "";
        showError(state, e);
      } finally {
        choose.disabled = false;
      }
    });
    const actions = h("td", { class: "actions", "data-th": "" });
    const deleteButton = h("button", { type: "button", class: "danger", "aria-label": `Delete demonstration ${d.id}` }, "Delete");
    deleteButton.addEventListener("click", () => {
      const yes = h("button", { type: "button", class: "danger" }, `Delete ${d.id}`);
      const no = h("button", { type: "button" }, "Cancel");
      const ask = h("span", { class: "confirm", role: "group", "aria-label": `Confirm deleting demonstration ${d.id}` },
        `Delete demonstration ${d.id}? `, yes, " ", no);
      no.addEventListener("click", () => {
        ask.replaceWith(deleteButton);
        deleteButton.focus();
      });
      yes.addEventListener("click", async () => {
        yes.disabled = no.disabled = true;
        try {
          await del(`/v1/demonstrations/${d.id}`, { signal: ctx.signal });
          tr.remove();
          changed();
        } catch (e) {
          if (ctx.signal.aborted) return;
          ask.replaceWith(deleteButton);
          showError(actions, e);
        }
      });
      deleteButton.replaceWith(ask);
      no.focus();
    });
    actions.append(h("a", { href: `#/play/demonstration/${d.id}`, "aria-label": `Play demonstration ${d.id}` }, "Play"), " ", deleteButton);
    tr.dataset.label = d.label ?? "unlabelled";
    tr.append(
      h("td", { "data-th": "Id" }, String(d.id)),
      h("td", { "data-th": "Label" }, choose, " ", state),
      h("td", { "data-th": "Source" }, d.source),
      h("td", { "data-th": "Binding" }, Object.entries(d.binding).map(([r, o]) => `${r}: ${o}`).join(", ") || "–"),
      h("td", { "data-th": "Steps" }, String(d.steps)),
      h("td", { "data-th": "Created" }, h("time", { datetime: d.created_at }, timestamp(d.created_at))),
      actions);
    return tr;
  };

  const restart = () => {
    stack.length = 0;
    token = null;
    load();
  };
  label.addEventListener("change", restart);
  source.addEventListener("change", restart);
  load();
  return load;  // the page shown, again
}

// The teaching episodes: the curve and a table, polled every 2 s while one
// is queued or running (every 6 s otherwise, to see new ones), until the
// user leaves the page; onChange() when they changed since the last poll.
function teaching(section, base, verb, ctx, later, onChange) {
  const figure = h("figure", { class: "curve-figure" });
  const legend = h("p", { class: "legend" },
    h("span", { class: "legend-key success" }, "● success"), " ", h("span", { class: "legend-key violation" }, "✕ violation"), " ",
    h("span", { class: "legend-key neither" }, "■ neither"), " ", h("span", { class: "legend-key pending" }, "○ not finished"));
  const summary = h("p", { id: "episodes-summary", role: "status" });
  const table = h("div", { class: "table-wrap" });
  replace(section, h("h2", { id: "h-episodes" }, "Teaching episodes"), summary, figure, legend, table);
  let shown = "";
  const poll = async () => {
    let all;
    try {
      all = await fetchAll(`${base}/episodes`, "episodes", { signal: ctx.signal });
    } catch (e) {
      if (ctx.signal.aborted) return;
      replace(summary);
      showError(summary, e);
      later(poll, POLL_IDLE_MS);
      return;
    }
    const busy = all.some((e) => !finished(e));
    const key = JSON.stringify(all.map((e) => [e.status, e.label, e.planning_seconds, e.demonstration?.label]));
    if (key !== shown) {
      if (shown) onChange();
      shown = key;
      draw(all);
    }
    later(poll, busy ? POLL_BUSY_MS : POLL_IDLE_MS);
  };
  const draw = (all) => {
    const done = all.filter(finished);
    const wins = done.filter((e) => e.label === "success").length;
    replace(summary, all.length
      ? `${all.length} episodes, ${done.length} finished, ${wins} labelled success by the validator.`
      : `No teaching episodes of ${verb} yet: start one with POST ${base}/episodes (see the README).`);
    replace(figure, curve(all, { label: `Learning curve of ${verb}: label and planning time per episode` }),
      h("figcaption", { class: "muted" }, "Planning time per episode; the mark is the validator's label of the robot's execution."));
    if (!all.length) {
      replace(table);
      return;
    }
    replace(table, h("table", { class: "stack episodes", "aria-label": "Teaching episodes" },
      h("thead", {}, h("tr", {}, ["#", "Execution", "Scenario", "Status", "Label", "Planning", "Robot's demonstration"].map((t) => h("th", {}, t)))),
      h("tbody", {}, all.map((e, i) => h("tr", {},
        h("td", { "data-th": "#" }, String(i + 1)),
        h("td", { "data-th": "Execution" }, h("a", { href: `#/play/execution/${e.id}` }, String(e.id))),
        h("td", { "data-th": "Scenario" }, e.scenario_ref ?? `${e.scenario}#${e.index}`),
        h("td", { "data-th": "Status" }, e.status),
        h("td", { "data-th": "Label", class: e.label ?? "" }, e.label ?? "–"),
        h("td", { "data-th": "Planning" }, seconds(e.planning_seconds)),
        h("td", { "data-th": "Robot's demonstration" }, e.demonstration
          ? (e.demonstration.deleted ? `${e.demonstration.id} (deleted)`
            : h("span", {}, h("a", { href: `#/play/demonstration/${e.demonstration.id}` }, String(e.demonstration.id)),
                ` (${e.demonstration.label ?? "unlabelled"})`))
          : "–"))))));
  };
  poll();
}
