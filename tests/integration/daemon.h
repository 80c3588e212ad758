// Daemon: a real `verbd serve` process for integration tests, on a free
// loopback port (--listen 127.0.0.1:0; the port is read from its first
// stdout line) with its own database file. Tests speak only HTTP to it.
// In the PostgreSQL variant of the tests (VERBD_TEST_POSTGRES set) the daemon
// runs on a PostgreSQL database instead of the file (daemon_db).
//
// Owns the child process: the destructor stops it (SIGKILL if still
// running), and the child is killed when the test process dies. Not thread-safe; client() returns a new client per call.
#pragma once

#include <httplib.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "support/pg_test_db.h"

namespace verbd::testing {

inline std::string temp_dir(const std::string& tag) {
  auto dir = std::filesystem::temp_directory_path() /
             ("verbd-" + tag + "-" + std::to_string(getpid()) + "-" +
              std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  std::filesystem::create_directories(dir);
  return dir.string();
}

// Kills a child process this test started (SIGKILL), reaps it and sets
// `pid` to -1; nothing when it is not running (pid <= 0).
inline void kill_and_reap(pid_t& pid) {
  if (pid <= 0) return;
  ::kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  pid = -1;
}

// What `verbd serve --db` gets for the database file `path`: the path, or in
// the PostgreSQL variant a fresh database's URI (fresh_pg_database), the same
// one whenever this process names the same path again, so that a test
// restarting its daemon "on the same file" finds its data again. A
// PostgreSQL URI (a test that shares one database between processes) is
// passed as it is.
inline std::string daemon_db(const std::string& path) {
  if (!pg_test_cluster() || path.rfind("postgresql://", 0) == 0 || path.rfind("postgres://", 0) == 0) return path;
  static std::map<std::string, std::string> databases;
  auto at = databases.find(path);
  if (at != databases.end()) return at->second;
  const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
  const auto* suite = ::testing::UnitTest::GetInstance()->current_test_suite();
  const std::string tag = test != nullptr ? test->name() : suite != nullptr ? suite->name() : "daemon";
  return databases.emplace(path, *fresh_pg_database(tag)).first->second;
}

class Daemon {
 public:
  explicit Daemon(std::string db, std::vector<std::string> extra = {}) : db_(std::move(db)), extra_(std::move(extra)) {}
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;
  ~Daemon() { kill_hard(); }

  // Starts the server and waits until /readyz answers 200. False on failure.
  bool start() {
    const std::string db = daemon_db(db_);
    int out[2];
    if (pipe(out) != 0) return false;
    pid_ = fork();
    if (pid_ == 0) {
      // Dies with the test (even one that aborts): an orphan would hold ctest's output pipe open.
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      dup2(out[1], STDOUT_FILENO);
      close(out[0]);
      close(out[1]);
      std::vector<std::string> args = {VERBD_BINARY, "serve", "--listen", "127.0.0.1:0", "--db", db,
                                       "--log-level", "warn"};
      // 8 HTTP threads unless the test chooses (a flag may be given once).
      if (std::find(extra_.begin(), extra_.end(), "--http-threads") == extra_.end()) {
        args.insert(args.end(), {"--http-threads", "8"});
      }
      args.insert(args.end(), extra_.begin(), extra_.end());
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(VERBD_BINARY, argv.data());
      _exit(127);
    }
    close(out[1]);
    FILE* f = fdopen(out[0], "r");
    char line[512] = {0};
    const bool got = f != nullptr && std::fgets(line, sizeof line, f) != nullptr;
    if (f != nullptr) std::fclose(f);
    if (!got) return false;
    const std::string s(line);
    const auto at = s.find("http://127.0.0.1:");
    if (at == std::string::npos) return false;
    port_ = std::stoi(s.substr(at + 17));
    for (int i = 0; i < 200; ++i) {
      auto res = client()->Get("/readyz");
      if (res && res->status == 200) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }

  std::unique_ptr<httplib::Client> client() const {
    auto c = std::make_unique<httplib::Client>("127.0.0.1", port_);
    c->set_read_timeout(30, 0);
    c->set_write_timeout(30, 0);
    c->set_connection_timeout(5, 0);
    return c;
  }

  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0 && ::kill(pid_, 0) == 0; }

  // Sends SIGTERM and waits; the exit status, or -1 on timeout.
  int terminate(std::chrono::milliseconds timeout = std::chrono::milliseconds(10000)) {
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    return wait_exit(timeout);
  }

  int wait_exit(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return -1;
  }

  void kill_hard() { kill_and_reap(pid_); }

 private:
  std::string db_;
  std::vector<std::string> extra_;
  pid_t pid_ = -1;
  int port_ = 0;
};

// Starts `d` with PATH set to `path` for the daemon only (what it finds as
// Graphviz `dot`); the test's own PATH is restored before returning.
inline bool start_with_path(Daemon& d, const std::string& path) {
  const char* was = std::getenv("PATH");
  const std::string saved = was != nullptr ? was : "";
  setenv("PATH", path.c_str(), 1);
  const bool started = d.start();
  setenv("PATH", saved.c_str(), 1);
  return started;
}

}  // namespace verbd::testing
