#include "storage/pg_db.h"

#include <libpq-fe.h>

#include "storage/store.h"

namespace verbd::storage {

// ---------------------------------------------------------------- PgParams

PgParams& PgParams::add(std::int64_t v) {
  values_.emplace_back(std::to_string(v));
  lengths_.push_back(0);
  formats_.push_back(0);
  return *this;
}

PgParams& PgParams::add(std::string_view v) {
  if (v.find('\0') != std::string_view::npos) nul_ = true;
  values_.emplace_back(std::string(v));
  lengths_.push_back(0);
  formats_.push_back(0);
  return *this;
}

PgParams& PgParams::add(bool v) { return add(std::string_view(v ? "true" : "false")); }

PgParams& PgParams::add_bytes(std::string_view bytes) {
  values_.emplace_back(std::string(bytes));
  lengths_.push_back(static_cast<int>(bytes.size()));
  formats_.push_back(1);
  return *this;
}

PgParams& PgParams::add_opt(const std::optional<std::string>& v) {
  return v ? add(std::string_view(*v)) : add_null();
}

PgParams& PgParams::add_opt(const std::optional<std::int64_t>& v) { return v ? add(*v) : add_null(); }

PgParams& PgParams::add_null() {
  values_.emplace_back(std::nullopt);
  lengths_.push_back(0);
  formats_.push_back(0);
  return *this;
}

std::vector<const char*> PgParams::values() const {
  std::vector<const char*> out;
  out.reserve(values_.size());
  for (const auto& v : values_) out.push_back(v ? v->c_str() : nullptr);
  return out;
}

// ---------------------------------------------------------------- PgRows

PgRows::PgRows(pg_result* res) : res_(res) {}

PgRows& PgRows::operator=(PgRows&& o) noexcept {
  if (this != &o) {
    if (res_ != nullptr) PQclear(res_);
    res_ = o.res_;
    o.res_ = nullptr;
  }
  return *this;
}

PgRows::~PgRows() {
  if (res_ != nullptr) PQclear(res_);
}

int PgRows::size() const { return res_ == nullptr ? 0 : PQntuples(res_); }

std::int64_t PgRows::affected() const {
  const char* n = res_ == nullptr ? "" : PQcmdTuples(res_);
  return *n == '\0' ? 0 : std::stoll(n);
}

bool PgRows::is_null(int row, int col) const { return PQgetisnull(res_, row, col) != 0; }

std::string PgRows::text(int row, int col) const {
  return std::string(PQgetvalue(res_, row, col), static_cast<std::size_t>(PQgetlength(res_, row, col)));
}

std::optional<std::string> PgRows::opt_text(int row, int col) const {
  if (is_null(row, col)) return std::nullopt;
  return text(row, col);
}

std::int64_t PgRows::int64(int row, int col) const {
  if (is_null(row, col)) return 0;
  return std::strtoll(PQgetvalue(res_, row, col), nullptr, 10);
}

bool PgRows::boolean(int row, int col) const { return !is_null(row, col) && PQgetvalue(res_, row, col)[0] == 't'; }

std::string PgRows::bytes(int row, int col) const {
  // BYTEA in text format is "\x" and two hex digits a byte (bytea_output = hex, set at connect).
  const char* p = PQgetvalue(res_, row, col);
  const auto n = static_cast<std::size_t>(PQgetlength(res_, row, col));
  if (n < 2 || p[0] != '\\' || p[1] != 'x') return {};
  const auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return 0;
  };
  std::string out;
  out.reserve((n - 2) / 2);
  for (std::size_t i = 2; i + 1 < n; i += 2) out.push_back(static_cast<char>(hex(p[i]) << 4 | hex(p[i + 1])));
  return out;
}

// ---------------------------------------------------------------- errors

Error pg_error(std::string_view sqlstate, const std::string& what, const std::string& detail) {
  const std::string_view cls = sqlstate.substr(0, std::min<std::size_t>(2, sqlstate.size()));
  if (sqlstate == kPgDiskFull) {
    return {ErrorCode::kUnavailable,
            "the disk holding the database is full; writes succeed again once space is freed (" + detail + ")",
            kStorageFull};
  }
  if (sqlstate.empty() || cls == "08") {  // no SQLSTATE: libpq lost the connection itself
    return {ErrorCode::kUnavailable, "the database connection failed; retry later (" + what + ": " + detail + ")", ""};
  }
  if (cls == "53" || cls == "57" || pg_retryable(sqlstate) || sqlstate == "55P03") {
    return {ErrorCode::kUnavailable, "the database is busy; retry later (" + what + ": " + detail + ")", ""};
  }
  return {ErrorCode::kInternal, what + ": " + detail + " (SQLSTATE " + std::string(sqlstate) + ")", ""};
}

// ---------------------------------------------------------------- PgConn

Result<std::unique_ptr<PgConn>> PgConn::connect(const std::string& uri) {
  // A server that does not answer fails the connect after 10 s, and a TCP
  // peer that vanished (a host down, a cut network) is found within about
  // a minute by keepalives instead of the kernel's two hours, unless the
  // URI says otherwise (its settings come after, and win).
  const char* const keys[] = {"connect_timeout", "keepalives", "keepalives_idle", "keepalives_interval",
                              "keepalives_count", "dbname", nullptr};
  const char* const values[] = {"10", "1", "30", "10", "3", uri.c_str(), nullptr};
  pg_conn* raw = PQconnectdbParams(keys, values, 1);
  std::unique_ptr<PgConn> conn(new PgConn(raw));
  if (raw == nullptr || PQstatus(raw) != CONNECTION_OK) {
    std::string why = raw == nullptr ? "out of memory" : PQerrorMessage(raw);
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    return Error{ErrorCode::kUnavailable, "cannot connect to the PostgreSQL database: " + why, "db"};
  }
  // libpq prints the server's notices (and the FATAL of a connection the
  // server ends) on stderr, which holds the daemon's JSON log: errors come
  // back as results instead, and notices are dropped.
  PQsetNoticeProcessor(raw, [](void*, const char*) {}, nullptr);
  // synchronous_commit on: a write that returned ok survives a crash of the
  // server. Timestamps are stored as RFC 3339 text, so the time zone only
  // matters for now(); hex BYTEA is what PgRows::bytes decodes. No
  // transaction of ours waits on anything but the database: one idle for a
  // minute belongs to a process that hangs (or was stopped) holding row
  // locks, and the server ends it so that the other processes go on.
  if (auto s = conn->exec("SET synchronous_commit TO on; SET TIME ZONE 'UTC'; SET bytea_output TO hex; "
                          "SET application_name TO 'verbd'; SET client_min_messages TO warning; "
                          "SET idle_in_transaction_session_timeout TO '60s'");
      !s) {
    return s.error();
  }
  return conn;
}

PgConn::~PgConn() {
  if (conn_ != nullptr) PQfinish(conn_);
}

Error PgConn::failed(pg_result* res, const std::string& sql) {
  const char* state = res == nullptr ? nullptr : PQresultErrorField(res, PG_DIAG_SQLSTATE);
  sqlstate_ = state == nullptr ? "" : state;
  std::string msg = res != nullptr ? PQresultErrorMessage(res) : PQerrorMessage(conn_);
  if (msg.empty()) msg = PQerrorMessage(conn_);
  while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
  if (res != nullptr) PQclear(res);
  if (sqlstate_.empty() && healthy()) sqlstate_ = "XX000";  // an error without a code, on a live connection
  const std::string head = sql.substr(0, std::min<std::size_t>(sql.size(), 60));
  return pg_error(sqlstate_, head, msg);
}

namespace {
Error nul_refused() {
  return Error{ErrorCode::kInvalid, "text holding a NUL character (U+0000) cannot be stored", ""};
}
}  // namespace

Result<PgRows> PgConn::query(const std::string& sql, const PgParams& params) {
  if (params.holds_nul()) return nul_refused();
  const auto values = params.values();
  pg_result* res = PQexecParams(conn_, sql.c_str(), params.size(), nullptr, values.data(), params.lengths().data(),
                                params.formats().data(), 0);
  const auto status = res == nullptr ? PGRES_FATAL_ERROR : PQresultStatus(res);
  if (status != PGRES_TUPLES_OK && status != PGRES_COMMAND_OK) return failed(res, sql);
  sqlstate_.clear();
  return PgRows(res);
}

Result<std::vector<PgRows>> PgConn::query_each(const std::string& sql, const std::vector<PgParams>& each) {
  // Chunks keep what the server answers before this side reads small, so
  // that neither side's socket buffer fills while the other waits.
  constexpr std::size_t kChunk = 128;
  for (const auto& p : each)
    if (p.holds_nul()) return nul_refused();
  std::vector<PgRows> out;
  out.reserve(each.size());
  for (std::size_t start = 0; start < each.size(); start += kChunk) {
    const std::size_t end = std::min(each.size(), start + kChunk);
    if (PQenterPipelineMode(conn_) != 1) return failed(nullptr, sql);
    std::size_t sent = 0;
    for (std::size_t i = start; i < end; ++i) {
      const auto values = each[i].values();
      if (PQsendQueryParams(conn_, sql.c_str(), each[i].size(), nullptr, values.data(), each[i].lengths().data(),
                            each[i].formats().data(), 0) != 1) {
        break;
      }
      ++sent;
    }
    const bool synced = PQpipelineSync(conn_) == 1;
    std::optional<Error> error;
    for (std::size_t i = 0; i < sent && synced; ++i) {
      pg_result* res = PQgetResult(conn_);
      if (res == nullptr) break;
      const auto status = PQresultStatus(res);
      if (!error && (status == PGRES_TUPLES_OK || status == PGRES_COMMAND_OK)) {
        out.emplace_back(res);
      } else if (!error) {
        error = failed(res, sql);  // the first failure; the rest were skipped (PGRES_PIPELINE_ABORTED)
      } else {
        PQclear(res);
      }
      if (pg_result* done = PQgetResult(conn_)) PQclear(done);  // the NULL that ends each statement's results
    }
    // Up to the sync's own result, then out of pipeline mode.
    for (pg_result* res = synced ? PQgetResult(conn_) : nullptr; res != nullptr; res = PQgetResult(conn_)) {
      const bool sync = PQresultStatus(res) == PGRES_PIPELINE_SYNC;
      PQclear(res);
      if (sync) break;
    }
    if (PQexitPipelineMode(conn_) != 1) broken_ = true;
    if (error) return *error;
    if (sent < end - start || !synced || broken_) {
      Error e = failed(nullptr, sql);
      broken_ = true;
      return e;
    }
  }
  sqlstate_.clear();
  return out;
}

Status PgConn::exec(const std::string& sql) {
  pg_result* res = PQexec(conn_, sql.c_str());
  // PQexec of several statements returns the last one's result; an error stops at the failing one.
  const auto status = res == nullptr ? PGRES_FATAL_ERROR : PQresultStatus(res);
  if (status != PGRES_TUPLES_OK && status != PGRES_COMMAND_OK) return failed(res, sql);
  PQclear(res);
  sqlstate_.clear();
  return Status::Ok();
}

bool PgConn::healthy() const { return conn_ != nullptr && !broken_ && PQstatus(conn_) == CONNECTION_OK; }
bool PgConn::idle() const { return conn_ != nullptr && PQtransactionStatus(conn_) == PQTRANS_IDLE; }
int PgConn::socket() const { return PQsocket(conn_); }
int PgConn::backend_pid() const { return PQbackendPID(conn_); }

// ---------------------------------------------------------------- PgPool

bool pg_connection_lost(const PgConn& conn) {
  const std::string& state = conn.sqlstate();
  return !conn.healthy() || state.rfind("08", 0) == 0 || state == "57P01" || state == "57P02" || state == "57P03";
}

PgPool::Lease& PgPool::Lease::operator=(Lease&& o) noexcept {
  if (this != &o) {
    if (pool_ != nullptr && conn_) pool_->give_back(std::move(conn_));
    pool_ = o.pool_;
    conn_ = std::move(o.conn_);
    o.pool_ = nullptr;
  }
  return *this;
}

PgPool::Lease::~Lease() {
  if (pool_ != nullptr && conn_) pool_->give_back(std::move(conn_));
}

Result<PgPool::Lease> PgPool::acquire() {
  {
    std::unique_lock lock(mu_);
    const bool got = freed_.wait_for(lock, wait_, [&] { return !idle_.empty() || open_ < size_; });
    if (!got) {
      return Error{ErrorCode::kUnavailable,
                   "every one of the " + std::to_string(size_) + " database connections is busy; retry later", ""};
    }
    while (!idle_.empty()) {
      auto conn = std::move(idle_.back());
      idle_.pop_back();
      // One the server closed while it sat idle (a restart, an idle
      // timeout) is noticed here, not by the caller's first statement.
      if (PQconsumeInput(conn->handle()) == 1 && conn->healthy()) return Lease(this, std::move(conn));
      --open_;
    }
    ++open_;  // reserved: connect outside the lock
  }
  auto conn = PgConn::connect(uri_);
  if (!conn) {
    std::lock_guard lock(mu_);
    --open_;
    freed_.notify_one();
    return conn.error();
  }
  return Lease(this, std::move(conn).value());
}

void PgPool::give_back(std::unique_ptr<PgConn> conn) {
  // A broken connection, or one a failure left inside a transaction, is
  // closed: the next caller opens a fresh one.
  if (!conn->healthy() || !conn->idle()) conn.reset();
  std::lock_guard lock(mu_);
  if (conn) idle_.push_back(std::move(conn));
  else --open_;
  freed_.notify_one();
}

}  // namespace verbd::storage
