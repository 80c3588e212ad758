// Scenario sets: upload one (YAML in the teacher's format, or JSON in SI
// units; from a file or typed in), the list, and a set's layouts previewed
// as small rooms (#/scenarios?set=ID).
import { h, replace } from "../dom.js";
import { get, post, seg } from "../api.js";
import { showError } from "../app.js";
import { preview } from "../room.js";
import { fetchAll, timestamp } from "../lists.js";

export async function render(root, _params, ctx) {
  const chosen = ctx.query.get("set");
  const list = h("section", { "aria-labelledby": "h-sets" });
  const shown = h("section", { "aria-labelledby": "h-preview", class: "set-preview" });
  replace(root, h("h1", {}, "Scenario sets"), uploadForm(ctx), list, chosen ? shown : "");
  await Promise.all([listSets(list, ctx, chosen), chosen ? previewSet(shown, chosen, ctx) : null]);
}

function uploadForm(ctx) {
  const file = h("input", { id: "sc-file", type: "file", accept: ".yaml,.yml,.json,application/yaml,application/json" });
  const text = h("textarea", { id: "sc-text", rows: 8, spellcheck: "false",
                               placeholder: "---\nstart:\n  - name: person\n    className: agent\n    attributes: {x: 50, y: 50}\n…" });
  const format = h("select", { id: "sc-format" },
    h("option", { value: "auto" }, "from the file name or text"), h("option", { value: "yaml" }, "YAML (teacher format)"),
    h("option", { value: "json" }, "JSON"));
  const verb = h("input", { id: "sc-verb", type: "text", spellcheck: "false", placeholder: "go" });
  const name = h("input", { id: "sc-name", type: "text", spellcheck: "false", placeholder: "go-teacher" });
  const result = h("div", { class: "upload-result", role: "status" });
  const submit = h("button", { type: "submit" }, "Upload");
  let fileName = "";
  file.addEventListener("change", async () => {
    const f = file.files?.[0];
    if (!f) return;
    fileName = f.name;
    text.value = await f.text();
    if (!name.value) name.value = f.name.replace(/\.(ya?ml|json)$/i, "");
  });
  const form = h("form", { class: "upload", "aria-labelledby": "h-upload" },
    h("h2", { id: "h-upload" }, "Upload a set"),
    h("div", { class: "field" }, h("label", { for: "sc-file" }, "File"), file),
    h("div", { class: "field" }, h("label", { for: "sc-text" }, "Scenarios (the file's text, or typed)"), text),
    h("div", { class: "row" },
      h("div", { class: "field" }, h("label", { for: "sc-format" }, "Format"), format),
      h("div", { class: "field" }, h("label", { for: "sc-verb" }, "Verb (YAML documents without one)"), verb),
      h("div", { class: "field" }, h("label", { for: "sc-name" }, "Name"), name)),
    h("p", {}, submit), result);
  form.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    const body = text.value;
    if (!body.trim()) {
      replace(result, h("p", { class: "error", role: "alert" }, "Choose a file or type the scenarios first."));
      return;
    }
    let kind = format.value;
    if (kind === "auto") kind = /\.json$/i.test(fileName) || /^\s*[[{]/.test(body) ? "json" : "yaml";
    const q = new URLSearchParams();
    if (verb.value.trim()) q.set("verb", verb.value.trim());
    if (name.value.trim()) q.set("name", name.value.trim());
    submit.disabled = true;
    replace(result, h("p", { class: "muted" }, "Uploading…"));
    try {
      const set = await post(`/v1/scenarios${q.toString() ? "?" + q : ""}`, body,
                             { type: kind === "json" ? "application/json" : "application/yaml", signal: ctx.signal });
      replace(result,
        h("p", { class: "ok" }, `Stored set ${set.id} (${set.name || "unnamed"}): ${set.count} scenarios. `,
          h("a", { href: `#/scenarios?set=${set.id}` }, "Preview it")),
        set.warnings?.length ? h("ul", { class: "warnings" }, set.warnings.map((w) => h("li", {}, w))) : "");
      location.hash = `#/scenarios?set=${set.id}`;
    } catch (e) {
      if (ctx.signal.aborted) return;
      replace(result);
      showError(result, e);
    } finally {
      submit.disabled = false;
    }
  });
  return form;
}

async function listSets(section, ctx, chosen) {
  replace(section, h("h2", { id: "h-sets" }, "Sets"), h("p", { class: "muted" }, "Loading…"));
  let sets;
  try {
    sets = await fetchAll("/v1/scenarios", "scenario_sets", { signal: ctx.signal });
  } catch (e) {
    if (ctx.signal.aborted) return;
    replace(section, h("h2", { id: "h-sets" }, "Sets"));
    showError(section, e);
    return;
  }
  replace(section, h("h2", { id: "h-sets" }, "Sets"));
  if (!sets.length) {
    section.append(h("p", { class: "muted" }, "No scenario sets yet: upload one above."));
    return;
  }
  section.append(h("div", { class: "table-wrap" },
    h("table", { class: "stack", "aria-label": "Scenario sets" },
      h("thead", {}, h("tr", {}, ["Id", "Name", "Scenarios", "Created", ""].map((t) => h("th", {}, t)))),
      h("tbody", {}, sets.map((s) => h("tr", { "aria-current": String(s.id) === chosen ? "true" : false },
        h("td", { "data-th": "Id" }, String(s.id)),
        h("td", { "data-th": "Name" }, s.name || "–"),
        h("td", { "data-th": "Scenarios" }, String(s.count)),
        h("td", { "data-th": "Created" }, timestamp(s.created_at)),
        h("td", { "data-th": "" }, h("a", { href: `#/scenarios?set=${s.id}`, "aria-label": `Preview set ${s.id}` }, "Preview"))))))));
}

async function previewSet(section, id, ctx) {
  replace(section, h("h2", { id: "h-preview" }, `Set ${id}`), h("p", { class: "muted" }, "Loading the layouts…"));
  let set;
  try {
    set = await get(`/v1/scenarios/${seg(id)}`, { signal: ctx.signal });
  } catch (e) {
    if (ctx.signal.aborted) return;
    replace(section, h("h2", { id: "h-preview" }, `Set ${id}`));
    showError(section, e);
    return;
  }
  replace(section, h("h2", { id: "h-preview" }, `Set ${set.id}: ${set.name || "unnamed"}`),
    h("p", { class: "muted" }, `${set.count} scenarios; each its index, its verb and its starting layout (25 × 25 m).`),
    h("ol", { class: "layouts", start: 0 }, set.scenarios.map((sc, i) =>
      h("li", { class: "layout", "data-index": i },
        h("figure", {}, preview(sc, { width: 160 }),
          h("figcaption", {}, h("strong", {}, `#${i}`), " ", sc.verb || h("span", { class: "muted" }, "no verb"),
            h("br"), h("span", { class: "muted" }, sc.objects.map((o) => o.name).join(", "))))))));
  section.scrollIntoView({ block: "start" });
}
