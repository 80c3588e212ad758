#include "storage/relational_codec.h"

#include <limits>
#include <unordered_map>
#include <vector>

namespace verbd::storage {

namespace {

void put_varint(std::string& out, std::uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<char>(v));
}

std::uint64_t zigzag(std::int64_t v) {
  return (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63);
}

std::int64_t unzigzag(std::uint64_t v) {
  return static_cast<std::int64_t>(v >> 1) ^ -static_cast<std::int64_t>(v & 1);
}

// A cursor over the blob; every read checks the bytes left.
class Reader {
 public:
  explicit Reader(std::string_view b) : b_(b) {}
  std::size_t left() const { return b_.size() - at_; }

  bool varint(std::uint64_t& v) {
    v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (at_ == b_.size()) return false;
      const auto byte = static_cast<std::uint8_t>(b_[at_++]);
      // The tenth byte may carry only the top bit of 64.
      if (shift == 63 && byte > 1) return false;
      v |= static_cast<std::uint64_t>(byte & 0x7f) << shift;
      if ((byte & 0x80) == 0) return true;
    }
    return false;
  }

  bool int32(std::int32_t& out) {
    std::uint64_t v = 0;
    if (!varint(v)) return false;
    return fits(unzigzag(v), out);
  }

  bool bytes(std::size_t n, std::string_view& out) {
    if (n > left()) return false;
    out = b_.substr(at_, n);
    at_ += n;
    return true;
  }

  static bool fits(std::int64_t v, std::int32_t& out) {
    if (v < std::numeric_limits<std::int32_t>::min() || v > std::numeric_limits<std::int32_t>::max()) return false;
    out = static_cast<std::int32_t>(v);
    return true;
  }

 private:
  std::string_view b_;
  std::size_t at_ = 0;
};

Error corrupt(const std::string& what) {
  return Error{"stored relational trace is corrupt: " + what, "relational"};
}

}  // namespace

std::string relational_to_blob(const RelationalTrace& trace) {
  std::unordered_map<std::string_view, std::uint64_t> index;
  std::vector<std::string_view> props;
  for (const auto& f : trace.fluents) {
    if (index.emplace(f.prop, props.size()).second) props.push_back(f.prop);
  }
  std::string out;
  out.push_back(static_cast<char>(kRelationalBlobV1));
  put_varint(out, zigzag(trace.length));
  put_varint(out, props.size());
  for (const auto p : props) {
    put_varint(out, p.size());
    out.append(p);
  }
  put_varint(out, trace.fluents.size());
  for (const auto& f : trace.fluents) {
    put_varint(out, index.at(f.prop));
    put_varint(out, zigzag(f.start));
    put_varint(out, zigzag(std::int64_t{f.end} - f.start));
  }
  return out;
}

Result<RelationalTrace> relational_from_blob(std::string_view blob) {
  if (blob.empty() || static_cast<std::uint8_t>(blob[0]) != kRelationalBlobV1) {
    return corrupt("not the binary form version " + std::to_string(kRelationalBlobV1));
  }
  Reader r(blob.substr(1));
  RelationalTrace t;
  if (!r.int32(t.length)) return corrupt("bad length");
  std::uint64_t count = 0;
  // Each proposition takes at least one byte (its size), each fluent three:
  // a count the bytes left cannot hold is refused before anything is allocated.
  if (!r.varint(count) || count > r.left()) return corrupt("bad proposition count");
  std::vector<std::string_view> props(count);
  for (auto& p : props) {
    std::uint64_t n = 0;
    if (!r.varint(n) || !r.bytes(n, p)) return corrupt("truncated proposition");
  }
  if (!r.varint(count) || count > r.left() / 3) return corrupt("bad fluent count");
  t.fluents.reserve(count);
  for (std::uint64_t i = 0; i < count; ++i) {
    std::uint64_t prop = 0;
    std::uint64_t span = 0;
    NamedFluent f;
    if (!r.varint(prop) || prop >= props.size()) return corrupt("bad proposition index");
    // |end - start| < 2^32 for any two int32: a larger span is refused before the sum.
    if (!r.int32(f.start) || !r.varint(span) || span > (std::uint64_t{1} << 33) ||
        !Reader::fits(std::int64_t{f.start} + unzigzag(span), f.end)) {
      return corrupt("bad fluent interval");
    }
    f.prop = props[prop];
    t.fluents.push_back(std::move(f));
  }
  if (r.left() != 0) return corrupt("trailing bytes");
  return t;
}

}  // namespace verbd::storage
