// `verbd worker`: a process without the HTTP API that runs execution jobs
// of a shared (PostgreSQL) store (issue #20). Its N simulator threads claim
// jobs with a lease they renew (server/jobs/executions.h), and its trainer
// (unless --train=false) builds the models of verbs that changed, claiming
// each verb for its build (server/jobs/trainer.h) as a `serve` process's
// trainer does, with the same work limits on stored traces; its ops port
// (--listen) serves /livez (the process runs), /readyz (the store answers;
// 503 once SIGTERM arrived) and /metrics (jobs running, claimed, finished,
// lease renewals that failed). SIGTERM or SIGINT: the running jobs stop
// within one planner decision and are handed back (queued, attempts + 1)
// for another worker, then the process exits 0. A SQLite file is one
// process's: the command refuses it (`verbd serve --workers N` runs jobs
// there).
#include <httplib.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <thread>

#include "server/commands.h"
#include "server/process_start.h"
#include "server/jobs/executions.h"
#include "server/jobs/trainer.h"
#include "server/json_log.h"
#include "server/serve_config.h"
#include "storage/open_store.h"

namespace verbd::cli {

namespace {

struct WorkerConfig {
  std::string db;
  std::string listen = "127.0.0.1:8081";
  int workers = 1;
  double lease_seconds = 10;
  double lease_renew_seconds = 2;
  int max_attempts = 10;
  std::string log_level = "info";
  int db_pool_size = 4;
  bool train = true;
  // The trainer's settings and the work limits of stored traces, under the
  // same flags as `verbd serve`'s (only these fields are read).
  server::ServeConfig training;
};

std::chrono::milliseconds ms_of(double seconds) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000));
}

std::string metrics_text(const jobs::Executions& ex, const jobs::Trainer* trainer, bool ready) {
  std::ostringstream out;
  auto metric = [&](const char* name, const char* type, const char* help, double value) {
    out << "# HELP " << name << " " << help << "\n# TYPE " << name << " " << type << "\n" << name << " " << value << "\n";
  };
  metric("verbd_worker_threads", "gauge", "Simulator threads of this worker (--workers).", ex.options().workers);
  metric("verbd_worker_jobs_running", "gauge", "Execution jobs running in this worker now.", ex.running());
  metric("verbd_worker_jobs_claimed_total", "counter", "Execution jobs this worker claimed.",
         static_cast<double>(ex.claimed()));
  metric("verbd_worker_jobs_finished_total", "counter",
         "Execution jobs this worker ended (an outcome stored, handed back, or found taken by another).",
         static_cast<double>(ex.finished()));
  metric("verbd_worker_lease_renewals_failed_total", "counter", "Lease renewals the store did not take.",
         static_cast<double>(ex.lease_renewals_failed()));
  if (trainer != nullptr) {
    const auto t = trainer->stats();
    metric("verbd_worker_model_builds_total", "counter", "Model builds this worker's trainer stored.",
           static_cast<double>(t.builds_ok));
    metric("verbd_worker_model_builds_failed_total", "counter", "Model builds that failed (retried after a backoff).",
           static_cast<double>(t.builds_failed));
    metric("verbd_worker_training_claims_refused_total", "counter",
           "Builds left to another process that held the verb's training claim.", static_cast<double>(t.claims_refused));
  }
  metric("verbd_worker_ready", "gauge", "1 while the store answers and the worker takes jobs.", ready ? 1 : 0);
  return out.str();
}

int run_worker(const WorkerConfig& cfg) {
  const sigset_t signals = server::block_stop_signals();
  auto log = server::make_json_logger(cfg.log_level);
  const auto fail = server::start_failure(log, "verbd worker");
  if (!storage::is_postgres_url(cfg.db)) {
    return fail("--db " + cfg.db + " is a SQLite file, which one process owns: `verbd worker` needs the shared "
                "PostgreSQL store (--db postgresql://user@host/db); with SQLite, run the jobs in the daemon "
                "(`verbd serve --workers N`)");
  }
  if (auto bad = server::lease_flags_error(cfg.lease_seconds, cfg.lease_renew_seconds)) return fail(*bad);
  std::string host;
  int port = 0;
  std::string error;
  if (!server::split_listen(cfg.listen, &host, &port, &error)) return fail(error);

  storage::StoreOptions store_options;
  // Enough connections for the simulator threads, the lease keeper, the trainer and the ops port.
  store_options.pool_size = std::max(cfg.db_pool_size, cfg.workers + 4);
  store_options.training_check = server::stored_trace_check(cfg.training.work_limits);
  store_options.on_excluded = server::log_excluded_demonstration(log);
  auto opened = storage::open_store(cfg.db, store_options);
  if (!opened) return fail(opened.error().message);
  std::unique_ptr<storage::Store> store = std::move(opened).value();

  jobs::ExecutionOptions options;
  options.workers = cfg.workers;
  options.shared_store = true;
  options.lease = ms_of(cfg.lease_seconds);
  options.renew_every = ms_of(cfg.lease_renew_seconds);
  options.max_attempts = cfg.max_attempts;
  // The trainer: a job waiting for models waits on it (and polls the
  // verb's stored trained_through, which another process may advance).
  std::unique_ptr<jobs::Trainer> trainer;
  if (cfg.train) {
    auto topts = server::trainer_options(cfg.training);
    topts.on_error = [log](std::int64_t verb_id, const std::string& why) {
      log(api::LogLevel::kWarn, {{"msg", "model build failed; retrying"}, {"verb_id", verb_id}, {"error", why}});
    };
    topts.on_left_out = server::log_left_out_of_signature(log);
    trainer = std::make_unique<jobs::Trainer>(*store, std::move(topts));
  }
  jobs::Executions executions(*store, options, trainer.get());

  std::atomic<bool> stopping{false};
  httplib::Server ops;
  ops.new_task_queue = [] { return new httplib::ThreadPool(2); };
  ops.Get("/livez", [](const httplib::Request&, httplib::Response& res) {
    res.set_content("{\"status\":\"alive\"}", "application/json");
  });
  ops.Get("/readyz", [&](const httplib::Request&, httplib::Response& res) {
    if (stopping.load()) {
      res.status = 503;
      res.set_content("{\"status\":\"stopping\"}", "application/json");
      return;
    }
    if (auto p = store->ping(); !p) {
      res.status = 503;
      res.set_content(nlohmann::json{{"status", "store unavailable"}, {"error", p.error().message}}.dump(),
                      "application/json");
      return;
    }
    res.set_content("{\"status\":\"ready\"}", "application/json");
  });
  ops.Get("/metrics", [&](const httplib::Request&, httplib::Response& res) {
    res.set_content(metrics_text(executions, trainer.get(), !stopping.load() && store->ping().ok()),
                    "text/plain; version=0.0.4");
  });
  const int bound = port == 0 ? ops.bind_to_any_port(host) : (ops.bind_to_port(host, port) ? port : -1);
  if (bound < 0) return fail("cannot listen on " + cfg.listen + " (address in use or not local?)");
  std::thread listener([&ops] { ops.listen_after_bind(); });

  if (trainer != nullptr) {
    if (auto started = trainer->start(); !started) {
      ops.stop();
      listener.join();
      return fail(started.error().message);
    }
  }
  if (auto started = executions.start(); !started) {
    ops.stop();
    listener.join();
    return fail(started.error().message);
  }
  log(api::LogLevel::kInfo, {{"msg", "worker running"}, {"ops", "http://" + host + ":" + std::to_string(bound)},
                             {"workers", cfg.workers}, {"train", cfg.train}, {"worker_id", executions.worker_id()},
                             {"lease_seconds", cfg.lease_seconds}, {"lease_renew_seconds", cfg.lease_renew_seconds},
                             {"pid", static_cast<int>(getpid())}});
  std::printf("verbd worker %s: ops on http://%s:%d\n", executions.worker_id().c_str(), host.c_str(), bound);
  std::fflush(stdout);

  int received = 0;
  while (received == 0) {
    timespec tick{0, 200'000'000};
    const int s = sigtimedwait(&signals, nullptr, &tick);
    if (s > 0) received = s;
  }
  stopping.store(true);
  log(api::LogLevel::kInfo, {{"msg", "stopping: handing the running jobs back"}, {"signal", strsignal(received)},
                             {"running_executions", executions.running()}});
  executions.shutdown();  // within one planner decision; each job queued again (attempts + 1)
  if (trainer != nullptr) trainer->shutdown();  // a build under way ends; its claim lapses or is released
  ops.stop();
  listener.join();
  log(api::LogLevel::kInfo, {{"msg", "stopped"}, {"claimed", executions.claimed()}, {"finished", executions.finished()}});
  return 0;
}

}  // namespace

void add_worker(CLI::App& app, Runner& run) {
  auto cfg = std::make_shared<WorkerConfig>();
  auto* cmd = app.add_subcommand(
      "worker",
      "Run execution jobs and model builds of a shared PostgreSQL store, without the HTTP API "
      "(ops port: /livez /readyz /metrics)");
  cmd->add_option("--db", cfg->db, "The shared store: a PostgreSQL connection URI (postgresql://user@host/db)")
      ->envname("VERBD_DB")->required();
  cmd->add_option("--listen", cfg->listen, "Ops address (/livez, /readyz, /metrics), host:port (port 0: any free port)")
      ->envname("VERBD_WORKER_LISTEN")->capture_default_str();
  cmd->add_option("--workers", cfg->workers,
                  "Simulator threads, one job each; planning is CPU-bound, so give at most the cores to spare")
      ->envname("VERBD_WORKERS")->check(CLI::Range(1, 256))->capture_default_str();
  cmd->add_option("--lease-seconds", cfg->lease_seconds,
                  "A claimed job's lease: a worker killed with its jobs leaves them to others after this long")
      ->envname("VERBD_LEASE_SECONDS")->check(CLI::Range(1.0, 3600.0))->capture_default_str();
  cmd->add_option("--lease-renew-seconds", cfg->lease_renew_seconds,
                  "How often the worker renews the leases of its running jobs (at most half of --lease-seconds)")
      ->envname("VERBD_LEASE_RENEW_SECONDS")->check(CLI::Range(0.1, 1800.0))->capture_default_str();
  cmd->add_option("--max-attempts", cfg->max_attempts,
                  "A job's attempts at most: one whose earlier attempts all ended without an outcome (a killed, "
                  "crashed or stopped process, or the database failing as it ended) fails instead of running again")
      ->envname("VERBD_MAX_ATTEMPTS")->check(CLI::Range(1, 1000))->capture_default_str();
  cmd->add_option("--db-pool-size", cfg->db_pool_size,
                  "Connections of the store's pool (at least --workers + 4 are opened)")
      ->envname("VERBD_DB_POOL_SIZE")->check(CLI::Range(1, 1000))->capture_default_str();
  cmd->add_option("--train", cfg->train,
                  "Build the models of verbs that changed (one process at a time per verb, by a claim in the "
                  "store); false: leave training to other processes")
      ->envname("VERBD_WORKER_TRAIN")->capture_default_str();
  cmd->add_option("--training-retry-seconds", cfg->training.training_retry_seconds,
                  "After a failed model build, wait this long before retrying it (as verbd serve)")
      ->envname("VERBD_TRAINING_RETRY_SECONDS")->check(CLI::Range(0.01, 3600.0))->capture_default_str();
  cmd->add_option("--max-trainer-memory-mb", cfg->training.max_trainer_memory_mb,
                  "MiB (estimated) the trainer may keep between builds (as verbd serve)")
      ->envname("VERBD_MAX_TRAINER_MEMORY_MB")->check(CLI::Range(std::size_t{0}, std::size_t{1} << 20))
      ->capture_default_str();
  const auto positive = CLI::Range(std::size_t{1}, std::numeric_limits<std::size_t>::max());
  cmd->add_option("--max-allen-pairs", cfg->training.work_limits.max_allen_pairs,
                  "A stored trace with more related fluent pairs trains no model (give serve's value)")
      ->envname("VERBD_MAX_ALLEN_PAIRS")->check(positive)->capture_default_str();
  cmd->add_option("--max-trace-cells", cfg->training.work_limits.max_trace_cells,
                  "A stored trace with more steps plus fluent durations trains no model (give serve's value)")
      ->envname("VERBD_MAX_TRACE_CELLS")->check(positive)->capture_default_str();
  cmd->add_option("--max-alignment-work", cfg->training.work_limits.max_alignment_work,
                  "A success whose alignment with its verb's signature computes more match values is left out of "
                  "the signature (give serve's value)")
      ->envname("VERBD_MAX_ALIGNMENT_WORK")->check(positive)->capture_default_str();
  cmd->add_option("--log-level", cfg->log_level, "debug, info, warn, error or off")
      ->envname("VERBD_LOG_LEVEL")->check(CLI::IsMember({"debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  cmd->callback([cfg, &run] { run = [cfg] { return run_worker(*cfg); }; });
}

}  // namespace verbd::cli
