// Allen relations between fluents and qualitative sequences (DESIGN.md §1).
//
// A pair of fluents is put in canonical order (a, b) so that a ends no later
// than b; on equal ends the earlier start comes first, then the smaller name.
// Inverse relations therefore never appear, and seven relations remain,
// tested in this order:
//   equals         a.start == b.start && a.end == b.end
//   starts-with    a.start == b.start
//   during         a.start >  b.start            (a lies inside b; on equal
//                                                 ends the order puts the
//                                                 earlier start first, so
//                                                 that is finishes-with)
//   before         a.end   <  b.start
//   meets          a.end   == b.start
//   overlaps       a.end   <  b.end              (a starts first, ends inside b)
//   finishes-with  otherwise: a.end == b.end, a starts first
// A pair is related only when b.start - a.end < window (window 0: unlimited).
//
// The qualitative sequence of a trace is the list of tokens (p rel q) of all
// related pairs of distinct fluents — two intervals of one proposition
// included — ordered by the pair's max end, then min start, then a.end, then
// b.start, then p's name, q's name and the relation. Pure functions;
// thread-safe given a SymbolTable that is no longer being written.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/qual/fluent.h"
#include "core/qual/symbol_table.h"

namespace verbd {

enum class AllenRelation : std::uint8_t {
  kEquals = 0,
  kStartsWith = 1,
  kDuring = 2,
  kBefore = 3,
  kMeets = 4,
  kOverlaps = 5,
  kFinishesWith = 6,
};

std::string_view allen_name(AllenRelation r);  // "equals", "starts-with", …
std::optional<AllenRelation> parse_allen(std::string_view name);

// True when (a, b) is the canonical order described above.
bool canonical_order(const Fluent& a, const Fluent& b, const SymbolTable& symbols);
// The relation of a canonically ordered pair.
AllenRelation allen_relation(const Fluent& a, const Fluent& b);

// One token (p rel q) packed into a 64-bit key: ids of at most 30 bits each.
struct AllenToken {
  PropId first = 0;
  AllenRelation rel = AllenRelation::kEquals;
  PropId second = 0;

  std::uint64_t key() const {
    return (std::uint64_t{first} << 33) | (std::uint64_t{second} << 3) |
           static_cast<std::uint64_t>(rel);
  }
  static AllenToken from_key(std::uint64_t k) {
    return {static_cast<PropId>(k >> 33), static_cast<AllenRelation>(k & 7u),
            static_cast<PropId>((k >> 3) & ((1u << 30) - 1))};
  }
  // "(p rel q)", the notation of the paper and of our JSON.
  std::string str(const SymbolTable& symbols) const;
  friend bool operator==(const AllenToken&, const AllenToken&) = default;
};

using TokenKey = std::uint64_t;

struct SequenceOptions {
  // Pairs with b.start - a.end >= window are not related; 0 = unlimited.
  std::int32_t window = 5;
  // At most this many partners per fluent (0 = unlimited): with the fluents
  // ordered by end (then by index), each fluent is related only to the
  // `partners` fluents just before it in that order (those that end latest
  // no later than it), of those within the window. Bounds the sequence at
  // partners × fluents tokens for data whose fluents overlap by the hundred.
  std::int32_t partners = 0;
};

// A qualitative sequence: the tokens in order, and for each token the indices
// (into the fluent vector it was made from) of its fluents a and b.
struct QualitativeSequence {
  std::vector<TokenKey> tokens;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> sources;

  std::size_t size() const { return tokens.size(); }
  bool empty() const { return tokens.empty(); }
};

QualitativeSequence make_sequence(const std::vector<Fluent>& fluents, const SymbolTable& symbols,
                                  const SequenceOptions& options = {});

// Parses "(p rel q)" back into a token, interning p and q.
Result<AllenToken> parse_token(std::string_view text, SymbolTable& symbols);

}  // namespace verbd
