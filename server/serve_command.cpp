// `verbd serve`: the daemon. Opens (and migrates) the store --db names
// (a SQLite file or a PostgreSQL database, storage/open_store.h), starts
// the trainer (builds left pending are queued again), installs the REST API
// on a cpp-httplib server, starts the execution workers (jobs a stopped or
// crashed server left behind are queued again), and runs until SIGTERM or
// SIGINT: then running execution jobs stop and are marked interrupted,
// /readyz fails, the trainer stops, in-flight requests finish, the WAL is
// checkpointed and the process exits 0.
#include <httplib.h>
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <thread>

#include "api/api.h"
#include "server/commands.h"
#include "server/http_server.h"
#include "server/jobs/heap_trim.h"
#include "server/json_log.h"
#include "server/process_start.h"
#include "server/serve_config.h"
#include "storage/open_store.h"

namespace verbd::cli {

namespace {

using nlohmann::json;

int run_serve(const server::ServeConfig& cfg) {
  // Signals are taken synchronously by this thread (sigtimedwait below).
  const sigset_t signals = server::block_stop_signals();
  auto log = server::make_json_logger(cfg.log_level);
  const auto fail = server::start_failure(log, "verbd serve");

  std::string host;
  int port = 0;
  std::string error;
  if (!server::split_listen(cfg.listen, &host, &port, &error)) return fail(error);
  if (auto bad = server::lease_flags_error(cfg.lease_seconds, cfg.lease_renew_seconds)) return fail(*bad);
  // Anyone who can reach a non-loopback address could change every model:
  // serving it without keys must be asked for by name.
  if (!server::is_loopback_host(host) && cfg.api_keys.empty() && !cfg.allow_unauthenticated) {
    return fail("--listen " + cfg.listen + " is reachable from other machines, but no --api-keys were given: "
                "give a key file (--api-keys / VERBD_API_KEYS), listen on 127.0.0.1, or pass "
                "--allow-unauthenticated (VERBD_ALLOW_UNAUTHENTICATED=true) when something in front authenticates");
  }

  storage::StoreOptions store_options;
  store_options.busy_timeout_ms = cfg.busy_timeout_ms;
  store_options.pool_size = cfg.db_pool_size;
  store_options.idempotency_ttl = std::chrono::seconds(static_cast<std::int64_t>(cfg.idempotency_ttl_seconds));
  store_options.max_batch = cfg.max_write_batch;
  // Stored demonstrations get the upload route's work-limit check before they train.
  store_options.training_check = server::stored_trace_check(cfg.work_limits);
  store_options.on_excluded = server::log_excluded_demonstration(log);
  // A PostgreSQL URI: the store other replicas and `verbd worker` processes
  // share (jobs are claimed with leases, their events go through it).
  const bool shared = storage::is_postgres_url(cfg.db);
  auto opened = storage::open_store(cfg.db, store_options);
  if (!opened) return fail(opened.error().message);
  std::unique_ptr<storage::Store> store = std::move(opened).value();

  api::ApiOptions options;
  options.max_body_bytes = cfg.max_body_bytes;
  options.streams.idle_timeout = std::chrono::milliseconds(static_cast<std::int64_t>(cfg.stream_idle_seconds * 1000));
  options.streams.max_event_connections = cfg.max_event_connections;
  options.streams.max_event_connections_per_client =
      server::client_share(cfg.max_event_connections_per_client, cfg.max_event_connections);
  options.streams.max_streams = static_cast<std::size_t>(cfg.max_streams);
  options.streams.max_streams_per_client =
      static_cast<std::size_t>(server::client_share(cfg.max_streams_per_client, cfg.max_streams));
  options.work_limits = cfg.work_limits;
  options.memory_budget_bytes = cfg.memory_budget_bytes;
  options.streams.max_recognizers = cfg.max_stream_recognizers;
  options.streams.max_total_recognizers = cfg.max_total_recognizers;
  options.streams.max_total_recognizer_bytes = cfg.max_stream_memory;
  options.streams.max_batch_work = cfg.work_limits.max_recognition_work;
  options.executions.workers = cfg.workers;
  options.executions.queue_capacity = static_cast<std::size_t>(cfg.execution_queue);
  options.executions.kept_logs = cfg.kept_execution_logs;
  options.executions.kept_log_bytes = cfg.kept_execution_log_bytes;
  options.executions.shared_store = shared;
  options.executions.lease = std::chrono::milliseconds(static_cast<std::int64_t>(cfg.lease_seconds * 1000));
  options.executions.renew_every =
      std::chrono::milliseconds(static_cast<std::int64_t>(cfg.lease_renew_seconds * 1000));
  options.executions.max_attempts = cfg.max_attempts;
  options.max_training_wait = std::chrono::milliseconds(static_cast<std::int64_t>(cfg.max_training_wait_seconds * 1000));
  options.max_training_waiters = static_cast<std::size_t>(cfg.max_training_waiters);
  options.training = server::trainer_options(cfg);
  options.training.on_error = [log](std::int64_t verb_id, const std::string& why) {
    log(api::LogLevel::kWarn, {{"msg", "model build failed; retrying"}, {"verb_id", verb_id}, {"error", why}});
  };
  options.training.on_left_out = server::log_left_out_of_signature(log);
  options.log = log;
  options.log_level = cfg.log_level == "debug"  ? api::LogLevel::kDebug
                      : cfg.log_level == "info" ? api::LogLevel::kInfo
                      : cfg.log_level == "warn" ? api::LogLevel::kWarn
                                                : api::LogLevel::kError;
  if (!cfg.api_keys.empty()) {
    auto keys = api::ApiKeys::read_file(cfg.api_keys);
    if (!keys) return fail(keys.error().describe());
    // The store keeps only the hashes, for audit; the file stays the source.
    if (auto r = store->replace_api_keys(keys->keys()); !r) return fail(r.error().message);
    options.keys = std::move(keys).value();
  }
  api::Api api(*store, std::move(options));
  // The trainer before serving: the first writes already reach it, and the
  // builds a stopped or crashed server left pending are queued again.
  if (auto started = api.trainer().start(); !started) return fail(started.error().message);

  server::GuardedServer svr(server::edge_limits(cfg));
  svr.set_tcp_nodelay(true);
  svr.set_refusal_sink([&api](const api::Refusal& r) { api.record_refusal(r); });
  api.install(svr);

  if (const int bound = svr.bind(host, port); bound < 0) {
    return fail(port == 0 ? "cannot listen on " + host + ": no free port"
                          : "cannot listen on " + cfg.listen + " (address in use or not local?)");
  } else {
    port = bound;
  }
  const std::string url = "http://" + (host.find(':') != std::string::npos ? "[" + host + "]" : host) + ":" +
                          std::to_string(port);
  std::thread listener([&svr] { svr.listen_after_bind(); });
  for (int i = 0; i < 500 && !svr.is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  if (auto started = api.executions().start(); !started) {
    svr.stop();
    listener.join();
    return fail(started.error().message);
  }

  log(api::LogLevel::kInfo, {{"msg", "listening"}, {"url", url}, {"db", storage::redacted_db(cfg.db)}, {"http_threads", cfg.http_threads},
                             {"workers", cfg.workers}, {"execution_queue", cfg.execution_queue},
                             {"requeued_executions", api.executions().queued()}, {"training_queue", api.trainer().queue_length()},
                             {"auth", !cfg.api_keys.empty()},
                             {"max_body_bytes", cfg.max_body_bytes}, {"pid", static_cast<int>(getpid())}});
  if (cfg.workers == 0 && !shared) {
    log(api::LogLevel::kWarn, {{"msg", "--workers 0 on a SQLite file: no process will run execution jobs "
                                       "(`verbd worker` needs PostgreSQL)"}});
  }
  std::printf("verbd listening on %s (database %s)\n", url.c_str(), storage::redacted_db(cfg.db).c_str());
  std::fflush(stdout);

  int received = 0;
  std::uint64_t trimmed_at = 0;
  for (int tick_no = 1; received == 0; ++tick_no) {
    timespec tick{0, 200'000'000};
    const int s = sigtimedwait(&signals, nullptr, &tick);
    if (s > 0) received = s;
    if (!svr.is_running()) break;  // the listener died on its own
    // Training and model snapshots allocate large temporary buffers, and
    // glibc keeps freed heap pages. Once a second, if anything happened,
    // give them back so an idle daemon stays small.
    const std::uint64_t activity = store->generation() + api.metrics().total();
    if (tick_no % 5 == 0 && activity != trimmed_at) {
      trimmed_at = activity;
      jobs::release_free_heap();
    }
  }
  const bool by_signal = received != 0;
  log(api::LogLevel::kInfo, {{"msg", "shutting down"}, {"signal", by_signal ? strsignal(received) : "listener stopped"},
                             {"running_executions", api.executions().running()}});
  // Running jobs stop within one planner decision and are stored as
  // interrupted (queued ones stay queued): the next start runs them again.
  // Their final events reach open event streams before draining ends those.
  api.executions().shutdown();
  api.set_draining(true);
  if (cfg.drain_seconds > 0) std::this_thread::sleep_for(std::chrono::duration<double>(cfg.drain_seconds));
  // The build in progress is finished or abandoned (pending training is
  // durable: the next start builds it); requests waiting for it answer now,
  // pending, so that stopping the server below does not wait them out.
  api.trainer().shutdown();
  svr.stop();  // stops accepting; waits for in-flight requests and idle keep-alives
  listener.join();
  if (auto c = store->checkpoint(); !c) {
    log(api::LogLevel::kWarn, {{"msg", "checkpoint failed"}, {"error", c.error().message}});
  }
  store.reset();
  log(api::LogLevel::kInfo, {{"msg", "stopped"}});
  return by_signal ? 0 : 1;
}

}  // namespace

void add_serve(CLI::App& app, Runner& run) {
  auto cfg = std::make_shared<server::ServeConfig>();
  auto* cmd = app.add_subcommand(
      "serve", "Run the verbd daemon: the REST API on SQLite or PostgreSQL storage (defaults: 127.0.0.1:8080, ./verbd.db)");
  server::add_serve_options(*cmd, *cfg);
  cmd->callback([cfg, &run] { run = [cfg] { return run_serve(*cfg); }; });
}

}  // namespace verbd::cli
