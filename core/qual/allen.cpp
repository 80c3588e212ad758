#include "core/qual/allen.h"

#include <algorithm>
#include <array>
#include <numeric>
#include <tuple>

namespace verbd {

namespace {
constexpr std::array<std::string_view, 7> kNames = {
    "equals", "starts-with", "during", "before", "meets", "overlaps", "finishes-with"};
}

std::string_view allen_name(AllenRelation r) { return kNames[static_cast<std::size_t>(r)]; }

std::optional<AllenRelation> parse_allen(std::string_view name) {
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    if (kNames[i] == name) return static_cast<AllenRelation>(i);
  }
  return std::nullopt;
}

bool canonical_order(const Fluent& a, const Fluent& b, const SymbolTable& symbols) {
  if (a.end != b.end) return a.end < b.end;
  if (a.start != b.start) return a.start < b.start;
  return !symbols.name_less(b.prop, a.prop);  // a's name <= b's name
}

AllenRelation allen_relation(const Fluent& a, const Fluent& b) {
  if (a.start == b.start && a.end == b.end) return AllenRelation::kEquals;
  if (a.start == b.start) return AllenRelation::kStartsWith;
  if (a.start > b.start) return AllenRelation::kDuring;
  if (a.end < b.start) return AllenRelation::kBefore;
  if (a.end == b.start) return AllenRelation::kMeets;
  if (a.end < b.end) return AllenRelation::kOverlaps;
  return AllenRelation::kFinishesWith;
}

std::string AllenToken::str(const SymbolTable& symbols) const {
  return "(" + symbols.name(first) + " " + std::string(allen_name(rel)) + " " +
         symbols.name(second) + ")";
}

QualitativeSequence make_sequence(const std::vector<Fluent>& fluents, const SymbolTable& symbols,
                                  const SequenceOptions& options) {
  struct Pair {
    std::uint32_t a, b;
    AllenRelation rel;
  };
  std::vector<Pair> pairs;
  const std::size_t n = fluents.size();
  auto relate = [&](std::uint32_t a, std::uint32_t b) {
    if (!canonical_order(fluents[a], fluents[b], symbols)) std::swap(a, b);
    const Fluent& fa = fluents[a];
    const Fluent& fb = fluents[b];
    if (options.window > 0 && std::int64_t{fb.start} - fa.end >= options.window) return;
    pairs.push_back({a, b, allen_relation(fa, fb)});
  };
  if (options.window <= 0 && options.partners <= 0) {
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) relate(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
    }
  } else {
    // Only pairs within the window can relate: with the fluents ordered by
    // end, the partners of j that end earlier (or at the same step) are the
    // ones whose end lies after start_j - window, a run just before j. This
    // keeps the work proportional to the related pairs, not to n^2 (the
    // pair set, and so the sorted sequence, is the same). A partner cap keeps
    // the last `partners` of that run.
    std::vector<std::uint32_t> by_end(n);
    for (std::size_t i = 0; i < n; ++i) by_end[i] = static_cast<std::uint32_t>(i);
    // Ties of end by start, then name: the partners a cap keeps do not
    // depend on the input order.
    std::sort(by_end.begin(), by_end.end(), [&](std::uint32_t x, std::uint32_t y) {
      const Fluent &fx = fluents[x], &fy = fluents[y];
      if (fx.end != fy.end) return fx.end < fy.end;
      if (fx.start != fy.start) return fx.start < fy.start;
      if (fx.prop != fy.prop) return symbols.name_less(fx.prop, fy.prop);
      return x < y;
    });
    for (std::size_t j = 0; j < n; ++j) {
      const auto last = by_end.begin() + static_cast<std::ptrdiff_t>(j);
      auto first = by_end.begin();
      if (options.window > 0) {
        const std::int64_t bound = std::int64_t{fluents[by_end[j]].start} - options.window;
        first = std::upper_bound(by_end.begin(), last, bound,
                                 [&](std::int64_t v, std::uint32_t x) { return v < fluents[x].end; });
      }
      if (options.partners > 0 && last - first > options.partners) first = last - options.partners;
      for (auto it = first; it != last; ++it) relate(*it, by_end[j]);
    }
  }
  std::sort(pairs.begin(), pairs.end(), [&](const Pair& x, const Pair& y) {
    const Fluent &xa = fluents[x.a], &xb = fluents[x.b];
    const Fluent &ya = fluents[y.a], &yb = fluents[y.b];
    if (xb.end != yb.end) return xb.end < yb.end;  // max end
    const auto xs = std::min(xa.start, xb.start), ys = std::min(ya.start, yb.start);
    if (xs != ys) return xs < ys;
    if (xa.end != ya.end) return xa.end < ya.end;
    if (xb.start != yb.start) return xb.start < yb.start;
    if (xa.prop != ya.prop) return symbols.name_less(xa.prop, ya.prop);
    if (xb.prop != yb.prop) return symbols.name_less(xb.prop, yb.prop);
    if (x.rel != y.rel) return x.rel < y.rel;
    return std::tie(x.a, x.b) < std::tie(y.a, y.b);  // total order: stable output
  });
  QualitativeSequence seq;
  seq.tokens.reserve(pairs.size());
  seq.sources.reserve(pairs.size());
  for (const Pair& p : pairs) {
    seq.tokens.push_back(AllenToken{fluents[p.a].prop, p.rel, fluents[p.b].prop}.key());
    seq.sources.emplace_back(p.a, p.b);
  }
  return seq;
}

Result<AllenToken> parse_token(std::string_view text, SymbolTable& symbols) {
  // "(p rel q)": p and q may contain spaces only inside parentheses, as in
  // Kerr's handwriting symbols "(x 3)"; split at the relation name.
  if (text.size() < 2 || text.front() != '(' || text.back() != ')') {
    return Error{"expected a token '(p relation q)', got '" + std::string(text) + "'", ""};
  }
  std::string_view inner = text.substr(1, text.size() - 2);
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    std::string needle(1, ' ');  // " relation " (built stepwise: GCC 12 warns on " " + s)
    needle.append(kNames[i]).push_back(' ');
    for (auto pos = inner.find(needle); pos != std::string_view::npos;
         pos = inner.find(needle, pos + 1)) {
      std::string_view p = inner.substr(0, pos), q = inner.substr(pos + needle.size());
      // Reject a split inside a parenthesised name: both halves must balance.
      auto balanced = [](std::string_view s) {
        int depth = 0;
        for (char c : s) {
          depth += c == '(' ? 1 : c == ')' ? -1 : 0;
          if (depth < 0) return false;
        }
        return depth == 0;
      };
      if (p.empty() || q.empty() || !balanced(p) || !balanced(q)) continue;
      return AllenToken{symbols.intern(p), static_cast<AllenRelation>(i), symbols.intern(q)};
    }
  }
  return Error{"no Allen relation in token '" + std::string(text) + "'", ""};
}

}  // namespace verbd
