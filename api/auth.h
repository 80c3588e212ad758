// ApiKeys: the bearer keys a server accepts, read from a key file, kept as
// SHA-256 hashes and checked in constant time.
//
// Key file: one key per line, `<scope> <name> <secret>` where scope is
// `read` (GET only) or `write` (everything); `<secret>` may also be given as
// `sha256:<64 hex digits>` so the file need not hold the secret itself.
// Blank lines and lines starting with '#' are ignored. Secrets must be at
// least 16 characters.
//
// Immutable after construction; check() is thread-safe.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/qual/result.h"
#include "storage/store.h"

namespace verbd::api {

enum class Access { kNone, kRead, kWrite };

std::string sha256_hex(std::string_view data);

class ApiKeys {
 public:
  ApiKeys() = default;  // no keys: authentication is off
  explicit ApiKeys(std::vector<storage::ApiKey> keys) : keys_(std::move(keys)) {}

  static Result<ApiKeys> parse(const std::string& text, const std::string& source);
  static Result<ApiKeys> read_file(const std::string& path);

  bool enabled() const { return !keys_.empty(); }
  // The access granted to a presented secret (compares every stored hash in
  // constant time, so timing does not tell which key nearly matched).
  Access check(std::string_view secret) const;
  const std::vector<storage::ApiKey>& keys() const { return keys_; }

 private:
  std::vector<storage::ApiKey> keys_;
};

}  // namespace verbd::api
