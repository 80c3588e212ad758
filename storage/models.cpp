// SqliteStore: learned models (tables `models`, `model_training`,
// `model_versions`) — training them inside the write transactions with the
// one training recipe (core/learn/training.h) and caching each verb's
// signature on the writer.
#include <algorithm>
#include <functional>

#include <nlohmann/json.hpp>

#include "storage/sqlite_store_internal.h"

namespace verbd::storage {

namespace {

// The lifted traces, with their ids, of a verb's demonstrations labelled
// success (and, `with_violations`, violation) that `may_train`, in id order.
struct LabelledTraces {
  std::vector<RelationalTrace> success, violation;
  std::vector<std::int64_t> success_ids, violation_ids;
};

using MayTrain = std::function<bool(std::int64_t id, const RelationalTrace& trace)>;

Result<LabelledTraces> read_labelled(SqliteDb& db, std::int64_t verb_id, bool with_violations,
                                     const MayTrain& may_train) {
  auto q = db.query(with_violations ? "SELECT id, binding, relational, label FROM demonstrations "
                                      "WHERE verb_id = ?1 AND label IN ('success', 'violation') ORDER BY id"
                                    : "SELECT id, binding, relational, label FROM demonstrations "
                                      "WHERE verb_id = ?1 AND label = 'success' ORDER BY id");
  q.bind(1, verb_id);
  LabelledTraces out;
  while (q.step()) {
    auto rel = relational_from_json(q.text(2));
    if (!rel) return internal("stored demonstration " + std::to_string(q.int64(0)), rel.error().describe());
    if (!may_train(q.int64(0), *rel)) continue;
    const bool success = q.text(3) == label_name(Label::kSuccess);
    (success ? out.success : out.violation).push_back(lift(*rel, parse_binding(q.text(1))));
    (success ? out.success_ids : out.violation_ids).push_back(q.int64(0));
  }
  if (q.error()) return from_query(q, "reading training traces");
  return out;
}

}  // namespace

bool SqliteStore::may_train(SqliteDb& db, std::int64_t verb_id, std::int64_t id, const RelationalTrace& trace) {
  if (!options_.training_check) return true;
  auto why = options_.training_check(trace);
  bool fresh = false;
  {
    std::lock_guard lock(excluded_mu_);
    if (!why) {
      auto it = excluded_.find(verb_id);
      if (it != excluded_.end()) it->second.erase(id);
      return true;
    }
    fresh = excluded_[verb_id].insert_or_assign(id, *why).second;
  }
  if (fresh && options_.on_excluded) {
    auto q = db.query("SELECT name FROM verbs WHERE id = ?1");
    q.bind(1, verb_id);
    options_.on_excluded(q.step() ? q.text(0) : "#" + std::to_string(verb_id), id, *why);
  }
  return false;
}

void SqliteStore::forget_excluded(std::int64_t id) {
  std::lock_guard lock(excluded_mu_);
  for (auto& [verb, ids] : excluded_) ids.erase(id);
}

Result<std::vector<Store::Excluded>> SqliteStore::excluded_from_training(const std::string& verb) {
  std::int64_t verb_id = 0;
  {
    VERBD_READER(r);
    auto v = verb_row(*r.get(), verb);
    if (!v) return v.error();
    verb_id = v->id;
  }
  std::lock_guard lock(excluded_mu_);
  std::vector<Excluded> out;
  auto it = excluded_.find(verb_id);
  if (it != excluded_.end()) {
    for (const auto& [id, why] : it->second) out.push_back({id, why});
  }
  return out;
}

Status SqliteStore::recheck_training(SqliteDb& db) {
  if (!options_.training_check) return Status::Ok();
  auto q = db.query("SELECT id, verb_id, relational FROM demonstrations WHERE label IN ('success', 'violation') "
                    "ORDER BY id");
  std::vector<std::int64_t> verbs;
  while (q.step()) {
    auto rel = relational_from_json(q.text(2));
    if (!rel) return internal("stored demonstration " + std::to_string(q.int64(0)), rel.error().describe());
    if (!may_train(db, q.int64(1), q.int64(0), *rel) &&
        std::find(verbs.begin(), verbs.end(), q.int64(1)) == verbs.end()) {
      verbs.push_back(q.int64(1));
    }
  }
  if (q.error()) return from_query(q, "checking stored demonstrations");
  for (auto verb_id : verbs) {
    // Retrained only when a stored model was trained on a demonstration now left out.
    bool trained_on_excluded = false;
    {
      std::lock_guard lock(excluded_mu_);
      for (const auto& [id, why] : excluded_[verb_id]) {
        auto t = db.query("SELECT 1 FROM model_training WHERE verb_id = ?1 AND demonstration_id = ?2");
        t.bind(1, verb_id).bind(2, id);
        trained_on_excluded = trained_on_excluded || t.step();
      }
    }
    if (!trained_on_excluded) continue;
    if (auto r = retrain(db, verb_id); !r) return r;
    if (auto r = rebuild_vfsms(db, verb_id); !r) return r;
  }
  return Status::Ok();
}

Result<Signature*> SqliteStore::cached_signature(SqliteDb& db, std::int64_t verb_id) {
  auto it = signatures_.find(verb_id);
  if (it != signatures_.end()) return &it->second;
  auto q = db.query("SELECT body FROM models WHERE verb_id = ?1 AND kind = 'signature'");
  q.bind(1, verb_id);
  Signature sig(default_signature_options());
  if (q.step()) {
    auto j = nlohmann::json::parse(q.text(0), nullptr, false);
    auto parsed = Signature::from_json(j, writer_symbols_);
    if (!parsed) return internal("stored signature of verb " + std::to_string(verb_id), parsed.error().describe());
    sig = std::move(parsed).value();
  } else if (q.error()) {
    return from_query(q, "reading signature");
  }
  return &signatures_.emplace(verb_id, std::move(sig)).first->second;
}

Status SqliteStore::write_signature(SqliteDb& db, std::int64_t verb_id, const Signature& sig,
                                    const std::vector<std::int64_t>& added_ids, bool replace_all) {
  touched_.push_back(verb_id);
  if (sig.count() == 0) {
    auto q = db.query("DELETE FROM models WHERE verb_id = ?1 AND kind = 'signature'");
    q.bind(1, verb_id);
    if (!q.run()) return from_query(q, "deleting signature");
    return Status::Ok();
  }
  // The next version continues the history, also after the model was
  // deleted (every demonstration gone) and trained anew.
  auto q = db.query(
      "INSERT INTO models(verb_id, kind, version, body, updated_at) VALUES (?1, 'signature', "
      "1 + (SELECT COALESCE(MAX(version), 0) FROM model_versions WHERE verb_id = ?1 AND kind = 'signature'), "
      "?2, ?3) "
      "ON CONFLICT(verb_id, kind) DO UPDATE SET version = excluded.version, body = excluded.body, "
      "updated_at = excluded.updated_at");
  const std::string now = now_rfc3339();
  q.bind(1, verb_id).bind(2, sig.to_json(writer_symbols_).dump()).bind(3, now);
  if (!q.run()) return from_query(q, "writing signature");
  if (replace_all) {
    auto del = db.query("DELETE FROM model_training WHERE verb_id = ?1 AND kind = 'signature'");
    del.bind(1, verb_id);
    if (!del.run()) return from_query(del, "clearing training set");
  }
  for (auto id : added_ids) {
    auto ins = db.query("INSERT INTO model_training(verb_id, kind, demonstration_id) VALUES (?1, 'signature', ?2)");
    ins.bind(1, verb_id).bind(2, id);
    if (!ins.run()) return from_query(ins, "recording training set");
  }
  auto hist = db.query(
      "INSERT INTO model_versions(verb_id, kind, version, trained_on, created_at) "
      "SELECT ?1, 'signature', m.version, "
      "(SELECT json_group_array(demonstration_id) FROM (SELECT demonstration_id FROM model_training "
      " WHERE verb_id = ?1 AND kind = 'signature' ORDER BY 1)), ?2 "
      "FROM models m WHERE m.verb_id = ?1 AND m.kind = 'signature'");
  hist.bind(1, verb_id).bind(2, now);
  if (!hist.run()) return from_query(hist, "recording the model's version");
  return Status::Ok();
}

Status SqliteStore::train_incremental(SqliteDb& db, const Verb& verb,
                                      const std::vector<std::pair<std::int64_t, RelationalTrace>>& lifted) {
  if (lifted.empty()) return Status::Ok();
  auto sig = cached_signature(db, verb.id);
  if (!sig) return sig.error();
  touched_.push_back(verb.id);
  std::vector<std::int64_t> ids;
  for (const auto& [id, trace] : lifted) {
    // One more training trace, as train_signature would add it.
    (*sig)->update(sequence_of(trace, writer_symbols_));
    ids.push_back(id);
  }
  return write_signature(db, verb.id, **sig, ids, false);
}

Status SqliteStore::retrain(SqliteDb& db, std::int64_t verb_id) {
  auto traces = read_labelled(db, verb_id, false, [&](std::int64_t id, const RelationalTrace& t) {
    return may_train(db, verb_id, id, t);
  });
  if (!traces) return traces.error();
  touched_.push_back(verb_id);
  Signature sig = train_signature(traces->success, writer_symbols_);
  auto w = write_signature(db, verb_id, sig, traces->success_ids, true);
  if (!w) return w;
  signatures_.insert_or_assign(verb_id, std::move(sig));
  return Status::Ok();
}

Status SqliteStore::write_model(SqliteDb& db, std::int64_t verb_id, ModelKind model_kind, const std::string& body,
                                const std::vector<std::int64_t>& ids) {
  const std::string kind = model_kind_name(model_kind);
  {
    // Unchanged training set: keep the version (training is deterministic).
    auto cur = db.query("SELECT 1 FROM models WHERE verb_id = ?1 AND kind = ?2");
    cur.bind(1, verb_id).bind(2, kind);
    const bool exists = cur.step();
    if (cur.error()) return from_query(cur, "reading model");
    if (exists) {
      std::vector<std::int64_t> have;
      auto t = db.query("SELECT demonstration_id FROM model_training WHERE verb_id = ?1 AND kind = ?2 ORDER BY 1");
      t.bind(1, verb_id).bind(2, kind);
      while (t.step()) have.push_back(t.int64(0));
      if (t.error()) return from_query(t, "reading training set");
      if (have == ids) return Status::Ok();
    }
  }
  const std::string now = now_rfc3339();
  auto q = db.query(
      "INSERT INTO models(verb_id, kind, version, body, updated_at) VALUES (?1, ?2, "
      "1 + (SELECT COALESCE(MAX(version), 0) FROM model_versions WHERE verb_id = ?1 AND kind = ?2), ?3, ?4) "
      "ON CONFLICT(verb_id, kind) DO UPDATE SET version = excluded.version, body = excluded.body, "
      "updated_at = excluded.updated_at");
  q.bind(1, verb_id).bind(2, kind).bind(3, body).bind(4, now);
  if (!q.run()) return from_query(q, "writing " + kind);
  auto del = db.query("DELETE FROM model_training WHERE verb_id = ?1 AND kind = ?2");
  del.bind(1, verb_id).bind(2, kind);
  if (!del.run()) return from_query(del, "clearing training set");
  for (auto id : ids) {
    auto ins = db.query("INSERT INTO model_training(verb_id, kind, demonstration_id) VALUES (?1, ?2, ?3)");
    ins.bind(1, verb_id).bind(2, kind).bind(3, id);
    if (!ins.run()) return from_query(ins, "recording training set");
  }
  auto hist = db.query(
      "INSERT INTO model_versions(verb_id, kind, version, trained_on, created_at) "
      "SELECT ?1, ?2, version, ?3, ?4 FROM models WHERE verb_id = ?1 AND kind = ?2");
  hist.bind(1, verb_id).bind(2, kind).bind(3, ids_json(ids)).bind(4, now);
  if (!hist.run()) return from_query(hist, "recording the model's version");
  return Status::Ok();
}

Status SqliteStore::rebuild_vfsms(SqliteDb& db, std::int64_t verb_id) {
  auto traces = read_labelled(db, verb_id, true, [&](std::int64_t id, const RelationalTrace& t) {
    return may_train(db, verb_id, id, t);
  });
  if (!traces) return traces.error();
  if (traces->success.empty() && traces->violation.empty()) {
    auto d = db.query("DELETE FROM models WHERE verb_id = ?1 AND kind IN ('vfsm-positive', 'vfsm-negative')");
    d.bind(1, verb_id);
    if (!d.run()) return from_query(d, "deleting vfsm");
    return Status::Ok();
  }
  auto p = write_model(db, verb_id, ModelKind::kVfsmPositive, train_vfsm_body(traces->success, writer_symbols_).dump(),
                       traces->success_ids);
  if (!p) return p;
  return write_model(db, verb_id, ModelKind::kVfsmNegative,
                     train_vfsm_body(traces->violation, writer_symbols_, true).dump(), traces->violation_ids);
}

Status SqliteStore::backfill_vfsms(SqliteDb& db) {
  auto q = db.query(
      "SELECT DISTINCT d.verb_id FROM demonstrations d WHERE d.label IN ('success', 'violation') AND NOT EXISTS "
      "(SELECT 1 FROM models m WHERE m.verb_id = d.verb_id AND m.kind = 'vfsm-positive') ORDER BY 1");
  std::vector<std::int64_t> ids;
  while (q.step()) ids.push_back(q.int64(0));
  if (q.error()) return from_query(q, "finding verbs without Verb FSMs");
  for (auto id : ids) {
    auto r = rebuild_vfsms(db, id);
    if (!r) return r;
  }
  return Status::Ok();
}

// ---------------------------------------------------------------- reads

Result<Model> SqliteStore::get_model(const std::string& verb, ModelKind model_kind) {
  const std::string kind = model_kind_name(model_kind);
  VERBD_READER(r);
  // One read transaction so that the body and its training set agree.
  if (!r->exec("BEGIN", nullptr)) return Error{ErrorCode::kUnavailable, r->errmsg(), ""};
  struct End {
    SqliteDb* db;
    ~End() { db->exec("COMMIT", nullptr); }
  } end{r.get()};
  auto v = verb_row(*r.get(), verb);
  if (!v) return v.error();
  auto q = r->query("SELECT version, body, updated_at FROM models WHERE verb_id = ?1 AND kind = ?2");
  q.bind(1, v->id).bind(2, kind);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading model");
    return Error{ErrorCode::kNotFound,
                 "verb '" + verb + "' has no " + kind + " yet: upload a demonstration labelled success", "kind"};
  }
  Model m{verb, model_kind, q.int64(0), q.text(1), {}, q.text(2)};
  auto t = r->query("SELECT demonstration_id FROM model_training WHERE verb_id = ?1 AND kind = ?2 ORDER BY 1");
  t.bind(1, v->id).bind(2, kind);
  while (t.step()) m.trained_on.push_back(t.int64(0));
  if (t.error()) return from_query(t, "reading training set");
  return m;
}

Result<Paged<ModelVersion>> SqliteStore::list_model_versions(const std::string& verb, ModelKind kind,
                                                             const Page& page) {
  VERBD_READER(r);
  auto v = verb_row(*r.get(), verb);
  if (!v) return v.error();
  auto q = r->query(
      "SELECT version, trained_on, created_at FROM model_versions WHERE verb_id = ?1 AND kind = ?2 "
      "AND version > ?3 ORDER BY version LIMIT ?4");
  q.bind(1, v->id).bind(2, model_kind_name(kind)).bind(3, page.after_id).bind(4, std::int64_t{page.size} + 1);
  std::vector<ModelVersion> out;
  while (q.step()) out.push_back(ModelVersion{q.int64(0), parse_ids(q.text(1)), q.text(2)});
  if (q.error()) return from_query(q, "listing model versions");
  return page_of(std::move(out), page, [](const ModelVersion& m) { return m.version; });
}

Result<std::vector<Model>> SqliteStore::list_models(ModelKind kind) {
  VERBD_READER(r);
  auto q = r->query(
      "SELECT v.name, m.version, m.body, m.updated_at FROM models m JOIN verbs v ON v.id = m.verb_id "
      "WHERE m.kind = ?1 ORDER BY v.name");
  q.bind(1, model_kind_name(kind));
  std::vector<Model> out;
  while (q.step()) out.push_back({q.text(0), kind, q.int64(1), q.text(2), {}, q.text(3)});
  if (q.error()) return from_query(q, "listing models");
  return out;
}

Result<std::vector<std::pair<std::int64_t, RelationalTrace>>> SqliteStore::training_traces(const std::string& verb) {
  VERBD_READER(r);
  auto v = verb_row(*r.get(), verb);
  if (!v) return v.error();
  auto traces = read_labelled(*r.get(), v->id, false, [&](std::int64_t id, const RelationalTrace& t) {
    return may_train(*r.get(), v->id, id, t);
  });
  if (!traces) return traces.error();
  std::vector<std::pair<std::int64_t, RelationalTrace>> out;
  for (std::size_t i = 0; i < traces->success.size(); ++i) {
    out.emplace_back(traces->success_ids[i], std::move(traces->success[i]));
  }
  return out;
}

}  // namespace verbd::storage
