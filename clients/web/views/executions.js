// #/executions: the jobs (status, verb, label, planning time, each linking
// to its player) and a form to start an execution or a teaching episode on
// a scenario of a set, chosen from previews of the layouts. Starting one
// goes to its player, which watches it live. The list refreshes while a job
// is queued or running.
import { h, replace, seconds } from "../dom.js";
import { get, post, seg } from "../api.js";
import { preview } from "../room.js";
import { showError } from "../app.js";

const POLL_MS = 2000;

async function all(path, member, signal, limit = 2000) {
  const out = [];
  let token = null;
  do {
    const sep = path.includes("?") ? "&" : "?";
    const q = `${sep}page_size=500${token ? `&page_token=${encodeURIComponent(token)}` : ""}`;
    const page = await get(path + q, { signal });
    out.push(...page[member]);
    token = page.next_page_token;
  } while (token && out.length < limit);
  return out;
}

export async function render(root, _params, ctx) {
  const listBox = h("div", { class: "exec-list" }, h("p", { class: "muted" }, "Loading…"));
  const formBox = h("div", {});
  replace(root, h("h1", {}, "Executions"),
    h("section", { "aria-labelledby": "start-head" }, h("h2", { id: "start-head" }, "Start"), formBox),
    h("section", { "aria-labelledby": "jobs-head" }, h("h2", { id: "jobs-head" }, "Jobs"), listBox));

  let timer = null;
  let shown = "";
  const refresh = async () => {
    timer = null;
    try {
      const jobs = await all("/v1/executions", "executions", ctx.signal);
      // Redrawn only when something changed (a focused link stays focused).
      const now = JSON.stringify(jobs);
      if (now !== shown) showList(listBox, jobs.reverse());
      shown = now;
      if (jobs.some((j) => j.status === "queued" || j.status === "running") && !ctx.signal.aborted) {
        timer = setTimeout(refresh, POLL_MS);
      }
    } catch (e) {
      if (ctx.signal.aborted) return;
      replace(listBox);
      showError(listBox, e);
    }
  };
  await Promise.all([refresh(), startForm(formBox, ctx)]);
  return () => {
    if (timer) clearTimeout(timer);
  };
}

function showList(box, jobs) {
  if (!jobs.length) {
    replace(box, h("p", { class: "muted" }, "No executions yet: start one above."));
    return;
  }
  const rows = jobs.map((j) =>
    h("tr", { dataset: { id: String(j.id), status: j.status } },
      h("td", {}, h("a", { href: `#/play/execution/${seg(j.id)}`, "aria-label": `Play execution ${j.id}` }, `#${j.id}`)),
      h("td", {}, j.episode ? "episode" : "execution"),
      h("td", {}, j.verb),
      h("td", { class: `exec-status status-${j.status}` }, j.status,
        j.status === "running" && j.progress?.max_actions ? ` ${j.progress.actions}/${j.progress.max_actions}` : ""),
      h("td", { class: j.label ?? "muted" }, j.label ?? "–"),
      h("td", {}, seconds(j.planning_seconds)),
      h("td", {}, `${j.scenario} #${j.index}`)));
  replace(box, h("div", { class: "table-wrap" },
    h("table", { "aria-label": "Executions" },
      h("thead", {}, h("tr", {}, ["Job", "Kind", "Verb", "Status", "Label", "Planning", "Scenario"].map((t) => h("th", {}, t)))),
      h("tbody", {}, rows))));
}

async function startForm(box, ctx) {
  const [verbs, sets] = await Promise.all([
    all("/v1/verbs", "verbs", ctx.signal),
    all("/v1/scenarios", "scenario_sets", ctx.signal),
  ]);
  if (!verbs.length || !sets.length) {
    replace(box, h("p", { class: "muted" },
      !verbs.length ? "No verbs yet: create one (see the README) to execute it." : "",
      !sets.length ? " No scenario sets yet: upload one on the " : "",
      !sets.length ? h("a", { href: "#/scenarios" }, "Scenarios page") : "",
      !sets.length ? " or with POST /v1/scenarios." : ""));
    return;
  }
  const verb = h("select", { id: "exec-verb", name: "verb" }, verbs.map((v) => h("option", { value: v.name }, v.name)));
  const set = h("select", { id: "exec-set", name: "scenario" },
    sets.map((s) => h("option", { value: String(s.id) }, `${s.name} (${s.count})`)));
  const kind = h("select", { id: "exec-kind", name: "kind" },
    h("option", { value: "executions" }, "Execution"), h("option", { value: "episodes" }, "Teaching episode"));
  const planner = h("select", { id: "exec-planner", name: "planner" },
    h("option", { value: "uct" }, "uct"), h("option", { value: "ml" }, "ml"));
  const iterations = h("input", { id: "exec-iterations", name: "iterations", type: "number", min: 1, step: 1, value: 500, inputmode: "numeric" });
  const seed = h("input", { id: "exec-seed", name: "seed", type: "number", min: 0, step: 1, value: 1, inputmode: "numeric" });
  const maxActions = h("input", { id: "exec-max-actions", name: "max_actions", type: "number", min: 1, max: 1000, step: 1,
                                  placeholder: "the scene's", inputmode: "numeric" });
  const index = h("input", { id: "exec-index", name: "index", type: "number", min: 0, step: 1, value: 0, inputmode: "numeric" });
  const previews = h("fieldset", { class: "layouts" }, h("legend", {}, "Layout"));
  const submit = h("button", { type: "submit" }, "Start");
  const problems = h("div", {});
  const field = (id, text, input) => h("div", { class: "field" }, h("label", { for: id }, text), input);
  const form = h("form", { class: "exec-form", "aria-label": "Start an execution or a teaching episode" },
    h("div", { class: "fields" },
      field("exec-kind", "Kind", kind), field("exec-verb", "Verb", verb), field("exec-set", "Scenario set", set),
      field("exec-index", "Scenario", index), field("exec-planner", "Planner", planner),
      field("exec-iterations", "Iterations", iterations), field("exec-seed", "Seed", seed),
      field("exec-max-actions", "Max actions", maxActions)),
    previews, h("div", { class: "actions" }, submit), problems);
  replace(box, form);

  // The previews of the chosen set: one radio per scenario, kept in step with the index field.
  let scenarios = [];
  const pick = (i) => {
    index.value = String(i);
    for (const r of previews.querySelectorAll("input[type=radio]")) r.checked = Number(r.value) === i;
  };
  const loadSet = async () => {
    replace(previews, h("legend", {}, "Layout"), h("p", { class: "muted" }, "Loading the layouts…"));
    try {
      const full = await get(`/v1/scenarios/${seg(set.value)}`, { signal: ctx.signal });
      scenarios = full.scenarios ?? [];
      index.max = String(Math.max(scenarios.length - 1, 0));
      const verbs = new Set(scenarios.map((s) => s.verb).filter(Boolean));
      if (verbs.size === 1 && [...verb.options].some((o) => o.value === [...verbs][0])) verb.value = [...verbs][0];
      replace(previews, h("legend", {}, `Layout (${scenarios.length} in ${full.name})`),
        h("div", { class: "layout-grid" }, scenarios.map((sc, i) => {
          const id = `layout-${i}`;
          const radio = h("input", { type: "radio", name: "layout", id, value: String(i), class: "sr-only" });
          radio.addEventListener("change", () => pick(i));
          return h("div", { class: "layout" }, radio,
            h("label", { for: id }, preview(sc, { width: 120, zoom: true }), h("span", {}, `#${i}${sc.verb ? ` ${sc.verb}` : ""}`)));
        })));
      pick(Math.min(Number(index.value) || 0, Math.max(scenarios.length - 1, 0)));
    } catch (e) {
      if (!ctx.signal.aborted) showError(previews, e);
    }
  };
  set.addEventListener("change", () => {
    index.value = "0";
    loadSet();
  });
  index.addEventListener("input", () => {
    const i = Number(index.value);
    if (Number.isInteger(i) && i >= 0 && i < scenarios.length) pick(i);
  });
  form.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    replace(problems);
    const body = { scenario: Number(set.value), index: Number(index.value), planner: planner.value };
    if (planner.value === "uct") body.iterations = Number(iterations.value);
    if (seed.value !== "") body.seed = Number(seed.value);
    if (maxActions.value !== "") body.max_actions = Number(maxActions.value);
    submit.disabled = true;
    submit.textContent = "Starting…";
    try {
      const job = await post(`/v1/verbs/${seg(verb.value)}/${kind.value}`, body, { signal: ctx.signal });
      location.hash = `#/play/execution/${job.id}`;
    } catch (e) {
      if (ctx.signal.aborted) return;
      showError(problems, e);
      submit.disabled = false;
      submit.textContent = "Start";
    }
  });
  await loadSet();
}
