// PgStore: learned models (tables `models`, `model_training`,
// `model_versions`) and the training reads and writes of the trainer,
// with SqliteStore's rules (storage/models.cpp). write_models locks the
// verb's row first, so that two builds of one verb — from this process or
// another — are written one after the other and the second sees the first
// (then refused with kConflict as a stale build or a changed model).
#include <algorithm>
#include <iterator>
#include <set>

#include "storage/pg_store_internal.h"

namespace verbd::storage {

namespace {

struct VerbCounters {
  std::string name;
  std::int64_t changes = 0, trained_through = 0;
};
Result<VerbCounters> verb_counters(PgConn& c, std::int64_t verb_id, bool lock = false) {
  auto q = c.query(std::string("SELECT name, changes, trained_through FROM verbs WHERE id = $1") +
                       (lock ? " FOR NO KEY UPDATE" : ""),
                   PgParams().add(verb_id));
  VERBD_PG_TRY(q);
  if (q->empty()) return Error{ErrorCode::kNotFound, "no verb " + std::to_string(verb_id), "verb"};
  return VerbCounters{q->text(0, 0), q->int64(0, 1), q->int64(0, 2)};
}

Result<std::vector<std::int64_t>> training_set(PgConn& c, std::int64_t verb_id, const std::string& kind) {
  auto q = c.query("SELECT demonstration_id FROM model_training WHERE verb_id = $1 AND kind = $2 ORDER BY 1",
                   PgParams().add(verb_id).add(kind));
  VERBD_PG_TRY(q);
  std::vector<std::int64_t> ids;
  ids.reserve(static_cast<std::size_t>(q->size()));
  for (int i = 0; i < q->size(); ++i) ids.push_back(q->int64(i, 0));
  return ids;
}

// The training set of the last version in the kind's history, replayed from its diffs.
Result<std::vector<std::int64_t>> last_version_set(PgConn& c, std::int64_t verb_id, const std::string& kind) {
  auto q = c.query("SELECT added, removed FROM model_versions WHERE verb_id = $1 AND kind = $2 ORDER BY version",
                   PgParams().add(verb_id).add(kind));
  VERBD_PG_TRY(q);
  std::set<std::int64_t> set;
  for (int i = 0; i < q->size(); ++i) {
    for (auto id : parse_ids(q->text(i, 1))) set.erase(id);
    for (auto id : parse_ids(q->text(i, 0))) set.insert(id);
  }
  return std::vector<std::int64_t>(set.begin(), set.end());
}

std::vector<std::int64_t> minus(const std::vector<std::int64_t>& a, const std::vector<std::int64_t>& b) {
  std::vector<std::int64_t> out;
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

struct ModelState {
  bool exists = false;
  std::int64_t last_version = 0;
  friend bool operator==(const ModelState&, const ModelState&) = default;
};
Result<ModelState> model_state(PgConn& c, std::int64_t verb_id, const std::string& kind) {
  auto q = c.query(
      "SELECT EXISTS (SELECT 1 FROM models WHERE verb_id = $1 AND kind = $2), "
      "(SELECT coalesce(max(version), 0) FROM model_versions WHERE verb_id = $1 AND kind = $2)",
      PgParams().add(verb_id).add(kind));
  VERBD_PG_TRY(q);
  return ModelState{q->boolean(0, 0), q->int64(0, 1)};
}

struct ModelPlan {
  std::string kind;
  const std::string* body = nullptr;  // the update's (which outlives the plan); null: delete the model
  ModelState state;
  bool unchanged = false;
  std::vector<std::int64_t> want, added, removed;
};

Result<ModelPlan> plan_model(PgConn& c, std::int64_t verb_id, const ModelUpdate& update) {
  ModelPlan plan;
  plan.kind = model_kind_name(update.kind);
  plan.body = update.body ? &*update.body : nullptr;
  auto state = model_state(c, verb_id, plan.kind);
  if (!state) return state.error();
  plan.state = *state;
  if (!plan.body) return plan;
  plan.want = update.trained_on;
  std::sort(plan.want.begin(), plan.want.end());
  plan.want.erase(std::unique(plan.want.begin(), plan.want.end()), plan.want.end());
  auto have = plan.state.exists ? training_set(c, verb_id, plan.kind) : last_version_set(c, verb_id, plan.kind);
  if (!have) return have.error();
  plan.unchanged = plan.state.exists && *have == plan.want;
  plan.added = minus(plan.want, *have);
  plan.removed = minus(*have, plan.want);
  return plan;
}

// The ids as a PostgreSQL array literal ({1,2,3}), for = ANY($n) / unnest($n).
std::string id_array(const std::vector<std::int64_t>& ids) {
  std::string out = "{";
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (i > 0) out += ',';
    out += std::to_string(ids[i]);
  }
  return out + "}";
}

Status write_model(PgConn& c, std::int64_t verb_id, std::int64_t through, const ModelPlan& plan,
                   const std::string& now) {
  const std::string& kind = plan.kind;
  if (!plan.body) {
    if (!plan.state.exists) return Status::Ok();
    auto d = c.query("DELETE FROM models WHERE verb_id = $1 AND kind = $2", PgParams().add(verb_id).add(kind));
    VERBD_PG_TRY(d);
    return Status::Ok();
  }
  if (plan.unchanged) return Status::Ok();
  const std::int64_t version = plan.state.last_version + 1;
  auto q = c.query(
      "INSERT INTO models(verb_id, kind, version, body, updated_at) VALUES ($1, $2, $3, $4, $5) "
      "ON CONFLICT (verb_id, kind) DO UPDATE SET version = excluded.version, body = excluded.body, "
      "updated_at = excluded.updated_at",
      PgParams().add(verb_id).add(kind).add(version).add(*plan.body).add(now));
  VERBD_PG_TRY(q);
  // The set's difference in two statements, whatever its size.
  const auto& removed = plan.state.exists ? plan.removed : std::vector<std::int64_t>{};
  if (!removed.empty()) {
    auto del = c.query(
        "DELETE FROM model_training WHERE verb_id = $1 AND kind = $2 AND demonstration_id = ANY($3::bigint[])",
        PgParams().add(verb_id).add(kind).add(id_array(removed)));
    VERBD_PG_TRY(del);
  }
  const auto& added = plan.state.exists ? plan.added : plan.want;
  if (!added.empty()) {
    auto ins = c.query(
        "INSERT INTO model_training(verb_id, kind, demonstration_id) SELECT $1, $2, unnest($3::bigint[])",
        PgParams().add(verb_id).add(kind).add(id_array(added)));
    VERBD_PG_TRY(ins);
  }
  auto hist = c.query(
      "INSERT INTO model_versions(verb_id, kind, version, added, removed, count, trained_through, created_at) "
      "VALUES ($1, $2, $3, $4, $5, $6, $7, $8)",
      PgParams().add(verb_id).add(kind).add(version).add(ids_json(plan.added)).add(ids_json(plan.removed))
          .add(static_cast<std::int64_t>(plan.want.size())).add(through).add(now));
  VERBD_PG_TRY(hist);
  return Status::Ok();
}

std::vector<Model> models_from(const PgRows& q, const std::string& verb, std::int64_t through) {
  std::vector<Model> out;
  for (int i = 0; i < q.size(); ++i) {
    if (auto kind = parse_model_kind(q.text(i, 0))) {
      out.push_back({verb, *kind, q.int64(i, 1), q.text(i, 2), {}, q.text(i, 3), through});
    }
  }
  return out;
}

}  // namespace

Result<std::vector<Store::Excluded>> PgStore::excluded_from_training(const std::string& verb) {
  auto v = find_verb(verb);
  if (!v) return v.error();
  return exclusions_.of_verb(v->id);
}

Result<TrainingDelta> PgStore::training_delta(std::int64_t verb_id, std::int64_t after) {
  return read_consistent<Result<TrainingDelta>>([&](PgConn& c) -> Result<TrainingDelta> {
    auto v = verb_counters(c, verb_id);
    if (!v) return v.error();
    TrainingDelta out;
    out.verb_id = verb_id;
    out.verb = v->name;
    out.through = v->changes;
    out.full = after <= 0 || after < v->trained_through || after > v->changes;
    PgParams p;
    p.add(verb_id);
    if (!out.full) p.add(after);
    auto q = c.query(out.full ? "SELECT id, label, binding, relational FROM demonstrations "
                                "WHERE verb_id = $1 AND label IN ('success', 'violation') ORDER BY id"
                              : "SELECT id, label, binding, relational FROM demonstrations "
                                "WHERE verb_id = $1 AND labelled_change > $2 ORDER BY id",
                     p);
    VERBD_PG_TRY(q);
    for (int i = 0; i < q->size(); ++i) {
      TrainingDemo d;
      d.id = q->int64(i, 0);
      if (!q->is_null(i, 1)) d.label = parse_label(q->text(i, 1));
      if (!in_training_set(d.label)) {
        exclusions_.forget(d.id);
        out.changed.push_back(std::move(d));
        continue;
      }
      auto t = exclusions_.trainable(v->name, verb_id, d.id, q->bytes(i, 3), q->text(i, 2));
      if (!t) return t.error();
      d.excluded = std::move(t->excluded);
      d.lifted = std::move(t->lifted);
      out.changed.push_back(std::move(d));
    }
    if (!out.full) {
      auto rm = c.query(
          "SELECT DISTINCT demonstration_id FROM training_removals WHERE verb_id = $1 AND change > $2 ORDER BY 1",
          PgParams().add(verb_id).add(after));
      VERBD_PG_TRY(rm);
      for (int i = 0; i < rm->size(); ++i) out.removed.push_back(rm->int64(i, 0));
    }
    return out;
  });
}

Result<std::vector<TrainingBacklog>> PgStore::training_backlog(bool every_labelled) {
  return read<Result<std::vector<TrainingBacklog>>>([&](PgConn& c) -> Result<std::vector<TrainingBacklog>> {
    auto q = c.query(
        "SELECT id, changes, trained_through FROM verbs v WHERE changes > trained_through OR ($1 AND EXISTS "
        "(SELECT 1 FROM demonstrations d WHERE d.verb_id = v.id AND d.label IN ('success', 'violation'))) "
        "ORDER BY id",
        PgParams().add(every_labelled));
    VERBD_PG_TRY(q);
    std::vector<TrainingBacklog> out;
    for (int i = 0; i < q->size(); ++i) out.push_back({q->int64(i, 0), q->int64(i, 1), q->int64(i, 2)});
    return out;
  });
}

Result<std::vector<Model>> PgStore::verb_models(std::int64_t verb_id) {
  return read_consistent<Result<std::vector<Model>>>([&](PgConn& c) -> Result<std::vector<Model>> {
    auto v = verb_counters(c, verb_id);
    if (!v) return v.error();
    auto q = c.query("SELECT kind, version, body, updated_at FROM models WHERE verb_id = $1 ORDER BY kind COLLATE \"C\"",
                     PgParams().add(verb_id));
    VERBD_PG_TRY(q);
    std::vector<Model> out = models_from(*q, v->name, v->trained_through);
    for (auto& m : out) {
      auto ids = training_set(c, verb_id, model_kind_name(m.kind));
      if (!ids) return ids.error();
      m.trained_on = std::move(ids).value();
    }
    return out;
  });
}

Result<std::map<ModelKind, std::int64_t>> PgStore::model_versions(std::int64_t verb_id) {
  return read<Result<std::map<ModelKind, std::int64_t>>>([&](PgConn& c) -> Result<std::map<ModelKind, std::int64_t>> {
    auto q = c.query("SELECT kind, version FROM models WHERE verb_id = $1", PgParams().add(verb_id));
    VERBD_PG_TRY(q);
    std::map<ModelKind, std::int64_t> out;
    for (int i = 0; i < q->size(); ++i) {
      if (auto kind = parse_model_kind(q->text(i, 0))) out[*kind] = q->int64(i, 1);
    }
    return out;
  });
}

Result<std::vector<Model>> PgStore::write_models(std::int64_t verb_id, std::int64_t through,
                                                 const std::vector<ModelUpdate>& updates) {
  // Planned from a consistent read before the write transaction, which
  // checks that no model changed since and applies only the differences.
  auto plans = read_consistent<Result<std::vector<ModelPlan>>>([&](PgConn& c) -> Result<std::vector<ModelPlan>> {
    std::vector<ModelPlan> out;
    for (const auto& u : updates) {
      auto plan = plan_model(c, verb_id, u);
      if (!plan) return plan.error();
      out.push_back(std::move(plan).value());
    }
    return out;
  });
  if (!plans) return plans.error();
  return write<Result<std::vector<Model>>>([&](PgConn& c, WriteEffects& fx) -> Result<std::vector<Model>> {
    // One build of the verb at a time, in any process; NO KEY: demonstrations
    // inserted meanwhile (which only share-lock the verb's key) do not wait.
    auto v = verb_counters(c, verb_id, true);
    if (!v) return v.error();
    if (through < v->trained_through || through > v->changes) {
      return Error{ErrorCode::kConflict,
                   "a stale build of verb '" + v->name + "': it read change " + std::to_string(through) +
                       ", the stored models include change " + std::to_string(v->trained_through) + " of " +
                       std::to_string(v->changes),
                   "through"};
    }
    const std::string now = now_rfc3339();
    for (const auto& plan : *plans) {
      auto state = model_state(c, verb_id, plan.kind);
      if (!state) return state.error();
      if (!(*state == plan.state)) {
        return Error{ErrorCode::kConflict,
                     "the " + plan.kind + " of verb '" + v->name + "' changed while this build was written", "through"};
      }
      if (auto w = write_model(c, verb_id, through, plan, now); !w) return w.error();
    }
    auto t = c.query("UPDATE verbs SET trained_through = $2 WHERE id = $1", PgParams().add(verb_id).add(through));
    VERBD_PG_TRY(t);
    auto rm = c.query("DELETE FROM training_removals WHERE verb_id = $1 AND change <= $2",
                      PgParams().add(verb_id).add(through));
    VERBD_PG_TRY(rm);
    const bool wrote = std::any_of(plans->begin(), plans->end(), [](const ModelPlan& p) {
      return p.body ? !p.unchanged : p.state.exists;
    });
    if (wrote || through > v->trained_through) fx.models_changed = true;
    // Without the bodies, as SqliteStore::write_models.
    auto q = c.query("SELECT kind, version, '' AS body, updated_at FROM models WHERE verb_id = $1 ORDER BY kind COLLATE \"C\"",
                     PgParams().add(verb_id));
    VERBD_PG_TRY(q);
    return models_from(*q, v->name, through);
  });
}

Result<Model> PgStore::get_model(const std::string& verb, ModelKind model_kind) {
  const std::string kind = model_kind_name(model_kind);
  return read_consistent<Result<Model>>([&](PgConn& c) -> Result<Model> {
    auto v = verb_row(c, verb, false);
    if (!v) return v.error();
    auto q = c.query("SELECT version, body, updated_at FROM models WHERE verb_id = $1 AND kind = $2",
                     PgParams().add(v->id).add(kind));
    VERBD_PG_TRY(q);
    if (q->empty()) {
      return Error{ErrorCode::kNotFound,
                   "verb '" + verb + "' has no " + kind + " yet: upload a demonstration labelled success", "kind"};
    }
    auto ids = training_set(c, v->id, kind);
    if (!ids) return ids.error();
    return Model{verb, model_kind, q->int64(0, 0), q->text(0, 1), std::move(ids).value(), q->text(0, 2),
                 v->trained_through};
  });
}

Result<Paged<ModelVersion>> PgStore::list_model_versions(const std::string& verb, ModelKind kind, const Page& page) {
  return read<Result<Paged<ModelVersion>>>([&](PgConn& c) -> Result<Paged<ModelVersion>> {
    auto v = verb_row(c, verb, false);
    if (!v) return v.error();
    auto q = c.query(
        "SELECT version, added, removed, count, trained_through, created_at FROM model_versions "
        "WHERE verb_id = $1 AND kind = $2 AND version > $3 ORDER BY version LIMIT $4",
        PgParams().add(v->id).add(model_kind_name(kind)).add(page.after_id).add(std::int64_t{page.size} + 1));
    VERBD_PG_TRY(q);
    std::vector<ModelVersion> out;
    for (int i = 0; i < q->size(); ++i) {
      out.push_back(ModelVersion{q->int64(i, 0), parse_ids(q->text(i, 1)), parse_ids(q->text(i, 2)), q->int64(i, 3),
                                 q->int64(i, 4), q->text(i, 5)});
    }
    return page_of(std::move(out), page, [](const ModelVersion& m) { return m.version; });
  });
}

Result<std::vector<Model>> PgStore::list_models(ModelKind kind) {
  return read<Result<std::vector<Model>>>([&](PgConn& c) -> Result<std::vector<Model>> {
    auto q = c.query(
        "SELECT v.name, m.version, m.body, m.updated_at, v.trained_through FROM models m "
        "JOIN verbs v ON v.id = m.verb_id WHERE m.kind = $1 ORDER BY v.name COLLATE \"C\"",
        PgParams().add(model_kind_name(kind)));
    VERBD_PG_TRY(q);
    std::vector<Model> out;
    for (int i = 0; i < q->size(); ++i) {
      out.push_back({q->text(i, 0), kind, q->int64(i, 1), q->text(i, 2), {}, q->text(i, 3), q->int64(i, 4)});
    }
    return out;
  });
}

Result<std::vector<std::pair<std::int64_t, RelationalTrace>>> PgStore::training_traces(const std::string& verb) {
  using Out = std::vector<std::pair<std::int64_t, RelationalTrace>>;
  return read<Result<Out>>([&](PgConn& c) -> Result<Out> {
    auto v = verb_row(c, verb, false);
    if (!v) return v.error();
    auto q = c.query(
        "SELECT id, binding, relational FROM demonstrations WHERE verb_id = $1 AND label = 'success' ORDER BY id",
        PgParams().add(v->id));
    VERBD_PG_TRY(q);
    Out out;
    for (int i = 0; i < q->size(); ++i) {
      auto t = exclusions_.trainable(verb, v->id, q->int64(i, 0), q->bytes(i, 2), q->text(i, 1));
      if (!t) return t.error();
      if (!t->excluded) out.emplace_back(q->int64(i, 0), std::move(t->lifted));
    }
    return out;
  });
}

}  // namespace verbd::storage
