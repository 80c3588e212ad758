// A burst of labelled uploads cut by SIGKILL, for the durability tests:
// four client threads upload varied fluent traces of verb go (3/4 success,
// 1/4 violation) until `kill_after` uploads were acknowledged (or `bound`
// passed), then the daemon is killed. Returns what was acknowledged.
// Runs on the test thread; the daemon is dead when it returns.
#pragma once

#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "daemon.h"
#include "http_util.h"

namespace verbd::testing {

// Varied fluent traces, so that the signature alignment has work to do.
inline json varied_trace(int i) {
  json fl = json::array();
  const int n = 3 + i % 5;
  for (int k = 0; k < n; ++k) {
    fl.push_back({{"p", "P" + std::to_string((i + k) % 7) + "(r" + std::to_string(i % 3) + ",home)"},
                  {"start", k},
                  {"end", k + 1 + (i + k) % 3}});
  }
  return {{"fluents", fl}};
}

// The ids of the acknowledged (201) uploads, each with its label. The verb go must exist.
inline std::map<std::int64_t, std::string> upload_until_sigkill(Daemon& d, std::size_t kill_after,
                                                                std::chrono::milliseconds bound) {
  std::map<std::int64_t, std::string> acknowledged;
  std::mutex mu;
  std::atomic<bool> stop{false};
  std::atomic<int> counter{0};
  std::vector<std::thread> writers;
  for (int t = 0; t < 4; ++t) {
    writers.emplace_back([&] {
      auto c = d.client();
      c->set_read_timeout(5, 0);
      while (!stop.load()) {
        const int i = counter.fetch_add(1);
        const std::string label = i % 4 == 3 ? "violation" : "success";
        const json body{{"label", label}, {"binding", {{"agent", "r" + std::to_string(i % 3)}}}, {"trace", varied_trace(i)}};
        auto a = post(*c, "/v1/verbs/go/demonstrations", body);
        if (a.status == 201) {
          std::lock_guard lock(mu);
          acknowledged[a.body["id"].get<std::int64_t>()] = label;
        } else if (a.status == 0) {
          break;  // the server is gone
        }
      }
    });
  }
  const auto end = std::chrono::steady_clock::now() + bound;
  while (std::chrono::steady_clock::now() < end) {
    {
      std::lock_guard lock(mu);
      if (acknowledged.size() >= kill_after) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(d.pid(), SIGKILL);
  stop = true;
  for (auto& w : writers) w.join();
  d.kill_hard();
  return acknowledged;
}

}  // namespace verbd::testing
