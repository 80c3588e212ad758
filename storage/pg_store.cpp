#include "storage/pg_store.h"

#include <libpq-fe.h>
#include <poll.h>

#include <random>
#include <sstream>

#include "storage/pg_store_internal.h"

namespace verbd::storage {

namespace {

// A token that tells this store's notifications from those of every other
// store on the database (another process, or another store in this one).
std::string random_instance() {
  std::random_device rd;
  std::ostringstream out;
  out << std::hex << rd() << rd() << rd();
  return out.str();
}

// Both generations as the sequences hold them.
constexpr const char* kReadGenerations =
    "SELECT g.last_value, m.last_value FROM verbd_generation g, verbd_models_generation m";

void fetch_max(std::atomic<std::uint64_t>& a, std::uint64_t v) {
  std::uint64_t cur = a.load(std::memory_order_acquire);
  while (cur < v && !a.compare_exchange_weak(cur, v, std::memory_order_acq_rel)) {
  }
}

}  // namespace

PgStore::PgStore(PgOptions options)
    : options_(std::move(options)),
      pool_(options_.uri, options_.pool_size, options_.pool_wait),
      exclusions_(options_.training_check, options_.on_excluded),
      instance_(random_instance()) {}

Result<std::unique_ptr<PgStore>> PgStore::open(const PgOptions& options) {
  auto store = std::unique_ptr<PgStore>(new PgStore(options));
  {
    auto lease = store->pool_.acquire();
    if (!lease) return lease.error();
    if (auto m = pg_migrate(**lease, "the PostgreSQL database"); !m) return m.error();
    // A process that died between a COMMIT and its bump left a change the
    // others never looked at: every start bumps both, for it.
    if (!store->bump_generations(**lease, true)) return Error{ErrorCode::kUnavailable, "the database failed at start", "db"};
    auto g = (*lease)->query(kReadGenerations);
    if (!g) return g.error();
    store->generation_ = static_cast<std::uint64_t>(g->int64(0, 0));
    store->models_generation_ = static_cast<std::uint64_t>(g->int64(0, 1));
  }
  // Keys that expired while no process ran go now, in bounded transactions.
  constexpr std::int64_t kPurgeBatch = 1000;
  for (;;) {
    auto purged = store->write<Result<std::int64_t>>(
        [&](PgConn& c, WriteEffects&) { return store->purge_idempotency(c, kPurgeBatch); }, true);
    if (!purged) return purged.error();
    if (*purged < kPurgeBatch) break;
  }
  store->watcher_ = std::thread([s = store.get()] { s->watch(); });
  // Once open returns, a change another process commits reaches this one
  // through NOTIFY (not only the next poll).
  {
    std::unique_lock lock(store->watch_mu_);
    store->watch_cv_.wait_for(lock, options.pool_wait, [&] { return store->listening_; });
  }
  return store;
}

PgStore::~PgStore() {
  {
    std::lock_guard lock(watch_mu_);
    stopping_ = true;
  }
  watch_cv_.notify_all();
  if (watcher_.joinable()) watcher_.join();
}

void PgStore::set_training_listener(TrainingListener listener) {
  std::lock_guard lock(listener_mu_);
  listener_ = std::move(listener);
}

void PgStore::tell_listener(const std::vector<std::pair<std::int64_t, std::int64_t>>& changes) {
  std::lock_guard lock(listener_mu_);
  if (!listener_) return;
  for (const auto& [verb_id, change] : changes) {
    try {
      listener_(verb_id, change);
    } catch (...) {  // the write committed: its caller gets its result
    }
  }
}

void PgStore::advance_generations(PgConn& conn, bool models) {
  // After the COMMIT, so that a process that sees the new value also sees
  // the change. The NOTIFY wakes the other processes' watchers (it is sent
  // when this statement's own transaction commits, after the nextval).
  if (bump_generations(conn, models)) return;
  // Lost after the COMMIT: without a bump no other process would look
  // again. The watcher makes it, at its next poll.
  owe_bump(models ? 2 : 1);
}

void PgStore::owe_bump(int want) {
  int had = bump_pending_.load();
  while (had < want && !bump_pending_.compare_exchange_weak(had, want)) {
  }
}

bool PgStore::bump_generations(PgConn& conn, bool models) {
  auto g = conn.query(
      "SELECT nextval('verbd_generation'), CASE WHEN $1 THEN nextval('verbd_models_generation') END, "
      "pg_notify('verbd_generation', '')",
      PgParams().add(models));
  if (!g) return false;
  fetch_max(generation_, static_cast<std::uint64_t>(g->int64(0, 0)));
  if (models) fetch_max(models_generation_, static_cast<std::uint64_t>(g->int64(0, 1)));
  return true;
}

void PgStore::note_write(const Error* error) {
  std::lock_guard lock(fault_mu_);
  if (error == nullptr) write_fault_.reset();
  else if (error->where == kStorageFull) write_fault_ = *error;
}

std::optional<Error> PgStore::write_fault() const {
  std::lock_guard lock(fault_mu_);
  return write_fault_;
}

void PgStore::watch() {
  std::unique_ptr<PgConn> conn;
  bool missed = false;  // the connection was lost: notifications may be missing
  for (;;) {
    {
      std::unique_lock lock(watch_mu_);
      if (stopping_) return;
    }
    if (!conn || !conn->healthy()) {
      conn.reset();
      auto c = PgConn::connect(options_.uri);
      if (c && (*c)->exec("LISTEN verbd_generation; LISTEN verbd_changes").ok()) {
        conn = std::move(c).value();
        {
          std::lock_guard lock(watch_mu_);
          listening_ = true;
        }
        watch_cv_.notify_all();
      } else {
        missed = true;
        std::unique_lock lock(watch_mu_);
        watch_cv_.wait_for(lock, options_.poll_interval, [&] { return stopping_; });
        continue;
      }
    }
    // Wait for a notification, or the poll interval.
    pollfd pfd{conn->socket(), POLLIN, 0};
    (void)::poll(&pfd, 1, static_cast<int>(options_.poll_interval.count()));
    if (PQconsumeInput(conn->handle()) == 0) {
      missed = true;
      conn.reset();  // lost: reconnect
      continue;
    }
    std::vector<std::pair<std::int64_t, std::int64_t>> changes;
    while (PGnotify* n = PQnotifies(conn->handle())) {
      if (std::string_view(n->relname) == "verbd_changes") {
        std::istringstream payload(n->extra);
        std::string from;
        std::int64_t verb_id = 0, change = 0;
        if (payload >> from >> verb_id >> change && from != instance_) changes.emplace_back(verb_id, change);
      }
      PQfreemem(n);
    }
    if (const int pending = bump_pending_.exchange(0); pending != 0 && !bump_generations(*conn, pending == 2)) {
      owe_bump(pending);  // tried again at the next poll
    }
    auto g = conn->query(kReadGenerations);
    if (!g) {
      missed = true;
      continue;
    }
    fetch_max(generation_, static_cast<std::uint64_t>(g->int64(0, 0)));
    fetch_max(models_generation_, static_cast<std::uint64_t>(g->int64(0, 1)));
    if (missed) {
      // Back after a lost connection: every verb with pending training is
      // told once, in place of the notifications that may have gone by.
      missed = false;
      auto backlog = conn->query("SELECT id, changes FROM verbs WHERE changes > trained_through ORDER BY id");
      if (backlog) {
        for (int i = 0; i < backlog->size(); ++i) changes.emplace_back(backlog->int64(i, 0), backlog->int64(i, 1));
      }
    }
    if (!changes.empty()) tell_listener(changes);
  }
}

Result<StoreStats> PgStore::stats() {
  return read<Result<StoreStats>>([&](PgConn& c) -> Result<StoreStats> {
    auto q = c.query(
        "SELECT (SELECT count(*) FROM verbs), (SELECT count(*) FROM demonstrations), (SELECT count(*) FROM models), "
        "(SELECT count(*) FROM scenarios), (SELECT coalesce(max(version), 0) FROM schema_version)");
    VERBD_PG_TRY(q);
    StoreStats s;
    s.verbs = q->int64(0, 0);
    s.demonstrations = q->int64(0, 1);
    s.models = q->int64(0, 2);
    s.scenario_sets = q->int64(0, 3);
    s.schema_version = static_cast<int>(q->int64(0, 4));
    for (auto st : kJobStatuses) s.executions.emplace_back(st, 0);
    auto ex = c.query("SELECT status, count(*) FROM executions GROUP BY status");
    VERBD_PG_TRY(ex);
    for (int i = 0; i < ex->size(); ++i) {
      if (auto st = parse_job_status(ex->text(i, 0))) {
        for (auto& [k, n] : s.executions)
          if (k == *st) n = ex->int64(i, 1);
      }
    }
    return s;
  });
}

Status PgStore::ping() {
  return read<Status>([&](PgConn& c) -> Status {
    auto v = pg_schema_version(c);
    if (!v) return v.error();
    if (*v != kSchemaVersion) {
      return Error{ErrorCode::kUnavailable,
                   "schema version " + std::to_string(*v) + " is not " + std::to_string(kSchemaVersion), "db"};
    }
    return Status::Ok();
  });
}

}  // namespace verbd::storage
