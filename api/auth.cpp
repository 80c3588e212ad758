#include "api/auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <fstream>
#include <sstream>

namespace verbd::api {

std::string sha256_hex(std::string_view data) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_Digest(data.data(), data.size(), md, &len, EVP_sha256(), nullptr);
  static const char* hex = "0123456789abcdef";
  std::string out;
  out.reserve(len * 2);
  for (unsigned int i = 0; i < len; ++i) {
    out.push_back(hex[md[i] >> 4]);
    out.push_back(hex[md[i] & 15]);
  }
  return out;
}

Result<ApiKeys> ApiKeys::parse(const std::string& text, const std::string& source) {
  std::vector<storage::ApiKey> keys;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string where = source + ":" + std::to_string(n);
    std::istringstream ls(line);
    std::string scope, name, secret, extra;
    if (!(ls >> scope) || scope[0] == '#') continue;
    if (!(ls >> name >> secret) || (ls >> extra)) {
      return Error{"expected `<read|write> <name> <secret>`", where};
    }
    if (scope != "read" && scope != "write") return Error{"scope must be read or write, not '" + scope + "'", where};
    storage::ApiKey k{name, "", scope == "write"};
    if (secret.rfind("sha256:", 0) == 0) {
      k.sha256_hex = secret.substr(7);
      if (k.sha256_hex.size() != 64 || k.sha256_hex.find_first_not_of("0123456789abcdef") != std::string::npos) {
        return Error{"sha256: must be followed by 64 lower-case hex digits", where};
      }
    } else {
      if (secret.size() < 16) return Error{"secret of key '" + name + "' is shorter than 16 characters", where};
      k.sha256_hex = sha256_hex(secret);
    }
    for (const auto& o : keys) {
      if (o.name == name) return Error{"key name '" + name + "' appears twice", where};
    }
    keys.push_back(std::move(k));
  }
  if (keys.empty()) return Error{"no keys in the file: remove --api-keys to run without authentication", source};
  return ApiKeys(std::move(keys));
}

Result<ApiKeys> ApiKeys::read_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) return Error{"cannot read the api key file", path};
  std::stringstream ss;
  ss << f.rdbuf();
  return parse(ss.str(), path);
}

Access ApiKeys::check(std::string_view secret) const {
  const std::string h = sha256_hex(secret);
  Access best = Access::kNone;
  for (const auto& k : keys_) {
    // Every key is compared in full: no early exit on a match.
    const bool match = k.sha256_hex.size() == h.size() && CRYPTO_memcmp(k.sha256_hex.data(), h.data(), h.size()) == 0;
    if (match) best = k.can_write ? Access::kWrite : (best == Access::kNone ? Access::kRead : best);
  }
  return best;
}

}  // namespace verbd::api
