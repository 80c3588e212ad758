// What the pages do with the daemon's lists: read every page of a paged
// list (page_size 500, the API's largest, following next_page_token), and
// show a stored time (RFC 3339, UTC) to people.
import { get } from "./api.js";

// Every item of `member` over all pages of `path` (a path without a query,
// or with one: the paging parameters are added).
export async function fetchAll(path, member, { signal } = {}) {
  const items = [];
  const sep = path.includes("?") ? "&" : "?";
  let token = null;
  do {
    const page = await get(`${path}${sep}page_size=500${token ? `&page_token=${encodeURIComponent(token)}` : ""}`, { signal });
    items.push(...page[member]);
    token = page.next_page_token;
  } while (token);
  return items;
}

// "2026-12-24T13:15:24.118Z" → "2026-12-24 13:15:24" (UTC, as stored).
export function timestamp(iso) {
  return String(iso ?? "").replace("T", " ").replace(/\.\d+|Z$/g, "");
}
