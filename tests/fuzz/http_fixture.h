// The HTTP fuzz fixture (http_fuzz.cpp, ndjson_fuzz.cpp): raw request bytes
// go through cpp-httplib's own request parser and verbd's real router,
// middleware and handlers (Api::install) on a SqliteStore in a temporary
// file, with API keys on — no socket. Server::process_request is protected,
// so a harness-local subclass exposes it and feeds it a MemoryStream over the
// input; up to kMaxRequests pipelined requests per input run as on one
// keep-alive connection, so request smuggling after a refusal is reached.
// A created stream's random id replaces "/v1/streams/$" in later requests.
//
// The database grows with what the inputs create, which would slow every
// later upload; the fixture starts over (new file, new Api) every
// kResetEvery inputs. Event streams (SSE) end as soon as the input is used
// up: the memory stream then stops being writable.
//
// Harness-local; not thread-safe (libFuzzer runs one input at a time). The
// objects live for the whole process (reachable, so not reported as leaks).
#pragma once

#include <httplib.h>
#include <stdlib.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "api/api.h"
#include "storage/sqlite_store.h"

namespace verbd::fuzz {

// The secrets of the fixture's keys (a dictionary entry and the seeds carry
// the write one, so the fuzzer gets past authentication).
inline constexpr const char* kWriteSecret = "fuzz-write-secret-0123456789";
inline constexpr const char* kReadSecret = "fuzz-read-secret-0123456789";

// A connection's bytes in memory: reads come from (a copy of) the input;
// the start of each response is kept for the fixture, the rest counted and
// dropped (all echoed to stderr with VERBD_FUZZ_ECHO set).
class MemoryStream final : public httplib::Stream {
 public:
  MemoryStream(const char* data, std::size_t size) : data_(data, size) {}
  bool is_readable() const override { return pos_ < data_.size(); }
  // Only streaming responses ask; keep them short once the client is done.
  bool is_writable() const override {
    return pos_ < data_.size() && ++writable_checks_ <= 4 && written_ < kMaxOutput;
  }
  ssize_t read(char* ptr, std::size_t size) override {
    const std::size_t n = std::min(size, data_.size() - pos_);
    std::memcpy(ptr, data_.data() + pos_, n);
    pos_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, std::size_t size) override {
    if (echo_) std::fwrite(ptr, 1, size, stderr);
    if (response_.size() < kKeptResponse) response_.append(ptr, std::min(size, kKeptResponse - response_.size()));
    written_ += size;
    return written_ > kMaxOutput ? -1 : static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 40000;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 8080;
  }
  socket_t socket() const override { return INVALID_SOCKET; }

  std::size_t remaining() const { return data_.size() - pos_; }
  // The start of the last response (since the last call).
  std::string take_response() { return std::exchange(response_, std::string()); }
  // Replaces `from` by `to` in the bytes not read yet.
  void substitute(const std::string& from, const std::string& to) {
    for (auto at = data_.find(from, pos_); at != std::string::npos; at = data_.find(from, at + to.size())) {
      data_.replace(at, from.size(), to);
    }
  }

 private:
  static constexpr std::size_t kMaxOutput = std::size_t{64} << 20;
  static constexpr std::size_t kKeptResponse = 4096;
  std::string data_;
  std::size_t pos_ = 0;
  std::string response_;
  std::size_t written_ = 0;
  mutable int writable_checks_ = 0;
  const bool echo_ = std::getenv("VERBD_FUZZ_ECHO") != nullptr;
};

class FuzzServer final : public httplib::Server {
 public:
  // As Server::process_and_close_socket does for one keep-alive connection.
  // Stream ids are random, so after a create the placeholder
  // "/v1/streams/$" in the rest of the input becomes the new stream's path:
  // the stream routes are reachable too.
  void serve(MemoryStream& strm, int max_requests) {
    for (int count = max_requests; count > 0 && strm.remaining() > 0; --count) {
      bool connection_closed = false;
      const bool ok = process_request(strm, count == 1, connection_closed, nullptr);
      if (const auto id = created_stream(strm.take_response())) strm.substitute("/v1/streams/$", "/v1/streams/" + *id);
      if (!ok || connection_closed) break;
    }
  }

 private:
  static std::optional<std::string> created_stream(const std::string& response) {
    static const std::string kLocation = "Location: /v1/streams/";
    const auto at = response.find(kLocation);
    if (at == std::string::npos) return std::nullopt;
    const auto begin = at + kLocation.size();
    const auto end = response.find_first_not_of("0123456789abcdef", begin);
    if (end == std::string::npos || end == begin) return std::nullopt;
    return response.substr(begin, end - begin);
  }
};

class HttpFixture {
 public:
  static constexpr int kMaxRequests = 8;
  static constexpr int kResetEvery = 2000;

  void run(const std::uint8_t* data, std::size_t size) {
    if (!server_ || ++inputs_ % kResetEvery == 0) reset();
    MemoryStream strm(reinterpret_cast<const char*>(data), size);
    server_->serve(strm, kMaxRequests);
  }

 private:
  void reset() {
    server_.reset();
    api_.reset();
    store_.reset();
    if (dir_.empty()) {
      // tmpfs when there is one: every write ends in an fsync.
      const bool shm = std::filesystem::is_directory("/dev/shm");
      std::string tmpl = shm ? "/dev/shm/verbd-fuzz-XXXXXX" : "/tmp/verbd-fuzz-XXXXXX";
      if (!mkdtemp(tmpl.data())) std::abort();
      dir_ = tmpl;
      static const std::string* const kRemoveAtExit = new std::string(dir_);
      std::atexit([] { std::filesystem::remove_all(*kRemoveAtExit); });
    }
    const std::string db = dir_ + "/fuzz.db";
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
    auto opened = storage::SqliteStore::open({db, 5000});
    if (!opened) {
      std::fprintf(stderr, "http fixture: cannot open %s: %s\n", db.c_str(), opened.error().message.c_str());
      std::abort();
    }
    store_ = std::move(opened).value();
    api::ApiOptions options;
    options.max_body_bytes = std::size_t{1} << 20;
    auto keys = api::ApiKeys::parse(std::string("write fuzz-writer ") + kWriteSecret + "\nread fuzz-reader " +
                                        kReadSecret + "\n",
                                    "fuzz.keys");
    if (!keys) std::abort();
    options.keys = std::move(keys).value();
    options.graphviz_timeout = std::chrono::milliseconds(1000);
    api_ = std::make_unique<api::Api>(*store_, std::move(options));
    server_ = std::make_unique<FuzzServer>();
    api_->install(*server_);
  }

  std::string dir_;
  std::unique_ptr<storage::SqliteStore> store_;
  std::unique_ptr<api::Api> api_;
  std::unique_ptr<FuzzServer> server_;
  int inputs_ = 0;
};

inline HttpFixture& http_fixture() {
  static HttpFixture* fixture = new HttpFixture();
  return *fixture;
}

}  // namespace verbd::fuzz
