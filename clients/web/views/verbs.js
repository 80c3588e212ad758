// The verbs: each with its roles, its demonstrations by label, the versions
// of its models and whether training is pending — all from the verb list
// itself (GET /v1/verbs: one request per 500 verbs), each linking to its page.
import { h, replace } from "../dom.js";
import { seg } from "../api.js";
import { fetchAll } from "../lists.js";
import { labelCounts, modelVersions, trainingState } from "../verb_facts.js";

export async function render(root, _params, ctx) {
  replace(root, h("h1", {}, "Verbs"), h("p", { class: "muted", role: "status" }, "Loading the verbs…"));
  const verbs = await fetchAll("/v1/verbs", "verbs", { signal: ctx.signal });
  replace(root, h("h1", {}, "Verbs"));
  if (!verbs.length) {
    root.append(h("p", { class: "muted" }, "No verbs yet. Create one with POST /v1/verbs (see the README)."));
    return;
  }
  const rows = verbs.map((v) =>
    h("tr", { "data-verb": v.name },
      h("td", { "data-th": "Verb" }, h("a", { href: `#/verbs/${seg(v.name)}` }, v.name)),
      h("td", { "data-th": "Roles" }, v.roles.join(", ")),
      h("td", { "data-th": "Demonstrations" }, labelCounts(v)),
      h("td", { "data-th": "Models" }, modelVersions(v.models)),
      h("td", { "data-th": "Training" }, trainingState(v.training))));
  root.append(h("div", { class: "table-wrap" },
    h("table", { "aria-label": "Verbs", class: "stack" },
      h("thead", {}, h("tr", {}, h("th", {}, "Verb"), h("th", {}, "Roles"), h("th", {}, "Demonstrations"),
                       h("th", {}, "Models"), h("th", {}, "Training"))),
      h("tbody", {}, rows))));
}
