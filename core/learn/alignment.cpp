#include "core/learn/alignment.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "core/learn/token_ids.h"

namespace verbd {

namespace {

// Everything below works on a transformed problem that has only one gap cost.
// With P_i = sum of the first i signature skip costs g, H'(i,j) = H(i,j) + P_i
// turns the scoring into
//   H'(i,j) = max(H'(i-1,j),                       skip signature token: free
//                 H'(i-1,j-1) + s_i  if a_i == b_j, match: s_i = m_i + g_i
//                 H'(i,j-1) - c)                    insert sequence token
// with H'(0,j) = -c*j and H'(i,0) = 0, and the true score is H'(n,m) - P_n.

constexpr std::uint32_t kAbsent = TokenIds::kNone;

struct Encoded {
  std::vector<std::uint32_t> sig, seq;
  std::uint32_t alphabet = 0;  // sequence symbols are 0 .. alphabet-1
};

// Maps tokens to small dense symbols so the inner loops compare 32-bit
// integers; signature tokens the sequence lacks get kAbsent (never equal).
Encoded encode(std::span<const TokenKey> sig, std::span<const TokenKey> seq) {
  constexpr std::size_t kAhead = 8;  // tokens whose slots are fetched ahead (token_ids.h)
  TokenIds ids(seq.size());
  Encoded e;
  e.seq.resize(seq.size());
  for (std::size_t j = 0; j < seq.size(); ++j) {
    if (j + kAhead < seq.size()) ids.prefetch(seq[j + kAhead]);
    e.seq[j] = ids.intern(seq[j]);
  }
  e.alphabet = static_cast<std::uint32_t>(ids.size());
  e.sig.resize(sig.size());
  for (std::size_t i = 0; i < sig.size(); ++i) {
    if (i + kAhead < sig.size()) ids.prefetch(sig[i + kAhead]);
    e.sig[i] = ids.find(sig[i]);  // TokenIds::kNone == kAbsent
  }
  return e;
}

// The matches of an encoding: each signature symbol's count in the sequence.
std::size_t matches_of(const Encoded& e) {
  std::vector<std::uint32_t> count(e.alphabet, 0);
  for (std::uint32_t x : e.seq) ++count[x];
  std::size_t total = 0;
  for (std::uint32_t x : e.sig) {
    if (x != kAbsent) total += count[x];
  }
  return total;  // at most 2^32 · 2^32: no overflow in 64 bits
}

// The last row of H' for rows a[0..n), columns b[0..m): row[j] for j=0..m.
// Two passes per row: the first (candidates from above and the diagonal) has
// no loop-carried dependency and vectorises; the second is the running max.
// GCC clones the loop for AVX2; clang 14 (the sanitizer builds) cannot clone
// a template, so it gets the default code only.
#if defined(__clang__)
#define VERBD_AVX2_CLONES
#else
#define VERBD_AVX2_CLONES __attribute__((target_clones("avx2", "default")))
#endif
template <typename S>
VERBD_AVX2_CLONES void last_row(
    const std::uint32_t* a, const S* s, std::size_t n, const std::uint32_t* b, std::size_t m, S c,
    S* row, S* tmp) {
  for (std::size_t j = 0; j <= m; ++j) row[j] = -c * static_cast<S>(j);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t ai = a[i];
    if (ai == kAbsent) continue;  // no match possible: the row equals the one above
    const S si = s[i];
    for (std::size_t j = 1; j <= m; ++j) {
      const S up = row[j];
      const S diag = row[j - 1] + si;
      tmp[j] = (b[j - 1] == ai && diag > up) ? diag : up;
    }
    S run = row[0];
    if (c == 0) {
      for (std::size_t j = 1; j <= m; ++j) {
        run = std::max(run, tmp[j]);
        row[j] = run;
      }
    } else {
      for (std::size_t j = 1; j <= m; ++j) {
        run = std::max(run - c, tmp[j]);
        row[j] = run;
      }
    }
  }
}

template <typename S>
struct Problem {
  std::vector<std::uint32_t> a, b;
  std::vector<S> s;
  S c;
  std::uint32_t alphabet;
};

enum Dir : std::uint8_t { kDiag, kLeft, kUp };

// Full-matrix fill and traceback of the block [i0,i1) x [j0,j1); appends its
// steps in order.
template <typename S>
void trace_block(const Problem<S>& p, std::size_t i0, std::size_t i1, std::size_t j0,
                 std::size_t j1, std::vector<AlignStep>& out) {
  const std::size_t n = i1 - i0, m = j1 - j0, w = m + 1;
  std::vector<std::uint8_t> dir((n + 1) * w);
  std::vector<S> prev(w), cur(w);
  for (std::size_t j = 0; j <= m; ++j) {
    prev[j] = -p.c * static_cast<S>(j);
    dir[j] = kLeft;
  }
  for (std::size_t i = 1; i <= n; ++i) {
    const std::uint32_t ai = p.a[i0 + i - 1];
    const S si = p.s[i0 + i - 1];
    cur[0] = 0;
    dir[i * w] = kUp;
    for (std::size_t j = 1; j <= m; ++j) {
      const S up = prev[j], left = cur[j - 1] - p.c;
      const bool eq = ai != kAbsent && p.b[j0 + j - 1] == ai;
      const S diag = eq ? prev[j - 1] + si : std::numeric_limits<S>::min();
      const S best = std::max({up, left, diag});
      cur[j] = best;
      // Preference when tracing back: match, then insert, then delete.
      dir[i * w + j] = (eq && diag == best) ? kDiag : (left == best ? kLeft : kUp);
    }
    std::swap(prev, cur);
  }
  std::vector<AlignStep> rev;
  std::size_t i = n, j = m;
  while (i > 0 || j > 0) {
    const std::uint8_t d = i == 0 ? std::uint8_t{kLeft} : j == 0 ? std::uint8_t{kUp} : dir[i * w + j];
    if (d == kDiag) {
      rev.push_back({AlignOp::kMatch, static_cast<std::uint32_t>(i0 + i - 1),
                     static_cast<std::uint32_t>(j0 + j - 1)});
      --i;
      --j;
    } else if (d == kLeft) {
      rev.push_back({AlignOp::kInsert, 0, static_cast<std::uint32_t>(j0 + j - 1)});
      --j;
    } else {
      rev.push_back({AlignOp::kDelete, static_cast<std::uint32_t>(i0 + i - 1), 0});
      --i;
    }
  }
  out.insert(out.end(), rev.rbegin(), rev.rend());
}

template <typename S>
void hirschberg(const Problem<S>& p, std::size_t i0, std::size_t i1, std::size_t j0,
                std::size_t j1, std::vector<AlignStep>& out) {
  const std::size_t n = i1 - i0, m = j1 - j0;
  if (n <= 1 || (n + 1) * (m + 1) <= kFullMatrixCells) {
    trace_block(p, i0, i1, j0, j1, out);
    return;
  }
  const std::size_t mid = i0 + n / 2;
  std::vector<S> fwd(m + 1), bwd(m + 1), tmp(m + 1);
  last_row<S>(p.a.data() + i0, p.s.data() + i0, mid - i0, p.b.data() + j0, m, p.c, fwd.data(),
              tmp.data());
  std::vector<std::uint32_t> ra(p.a.begin() + static_cast<std::ptrdiff_t>(mid),
                                p.a.begin() + static_cast<std::ptrdiff_t>(i1));
  std::vector<S> rs(p.s.begin() + static_cast<std::ptrdiff_t>(mid),
                    p.s.begin() + static_cast<std::ptrdiff_t>(i1));
  std::vector<std::uint32_t> rb(p.b.begin() + static_cast<std::ptrdiff_t>(j0),
                                p.b.begin() + static_cast<std::ptrdiff_t>(j1));
  std::reverse(ra.begin(), ra.end());
  std::reverse(rs.begin(), rs.end());
  std::reverse(rb.begin(), rb.end());
  last_row<S>(ra.data(), rs.data(), ra.size(), rb.data(), m, p.c, bwd.data(), tmp.data());
  std::size_t best_k = 0;
  S best = std::numeric_limits<S>::min();
  for (std::size_t k = 0; k <= m; ++k) {
    const S total = fwd[k] + bwd[m - k];
    if (total > best) {
      best = total;
      best_k = k;
    }
  }
  hirschberg(p, i0, mid, j0, j0 + best_k, out);
  hirschberg(p, mid, i1, j0 + best_k, j1, out);
}

// ---- Sparse kernels, for skip_sequence == 0 (the default) ----------------
// With no insertion cost H'(i,j) is the best total gain of a chain of
// matches (a_i' = b_j') increasing in both row and column inside [1,i] x
// [1,j]. So only the matches are visited: the value of the match (i,j),
// V(i,j) = s_i + H'(i-1,j-1), is s_i plus the largest V of an earlier row and
// an earlier column, read from prefix maxima over the columns (a Fenwick
// tree) that hold every earlier row's matches. Rows in order, each row's
// matches right to left (so a row does not read its own). Time
// O(matches · log m) plus the pass over the rows, memory linear in m,
// whatever the number of cells — long episodes share few tokens, so their
// matches are a tiny part of the matrix.

// For each sequence symbol, its positions in b, ascending (CSR form).
struct Columns {
  std::vector<std::uint32_t> start;  // alphabet + 1 offsets into pos
  std::vector<std::uint32_t> pos;
};

Columns index_columns(const std::vector<std::uint32_t>& b, std::uint32_t alphabet) {
  Columns c;
  c.start.assign(static_cast<std::size_t>(alphabet) + 1, 0);
  for (std::uint32_t x : b) ++c.start[x + 1];
  for (std::size_t x = 1; x < c.start.size(); ++x) c.start[x] += c.start[x - 1];
  c.pos.resize(b.size());
  std::vector<std::uint32_t> fill(c.start.begin(), c.start.end() - 1);
  for (std::size_t j = 0; j < b.size(); ++j) c.pos[fill[b[j]]++] = static_cast<std::uint32_t>(j);
  return c;
}

// The positions of symbol x in b, ascending.
std::span<const std::uint32_t> positions(const Columns& c, std::uint32_t x) {
  return {c.pos.data() + c.start[x], static_cast<std::size_t>(c.start[x + 1] - c.start[x])};
}

// Prefix maxima of the match values by column (Fenwick tree, 1-based).
template <typename S>
class PrefixMax {
 public:
  explicit PrefixMax(std::size_t m) : t_(m + 1, S{0}) {}
  // The largest value at columns [0, c), or 0.
  S below(std::size_t c) const {
    S best{0};
    for (; c > 0; c &= c - 1) best = std::max(best, t_[c]);
    return best;
  }
  // Records value v at column c.
  void raise(std::size_t c, S v) {
    for (std::size_t x = c + 1; x < t_.size(); x += x & (~x + 1)) t_[x] = std::max(t_[x], v);
  }
  std::vector<S>& data() { return t_; }

 private:
  std::vector<S> t_;
};

// The forward pass over rows [i0, i1): calls on_match(i, h, v) with the value
// v of row i's match at its h-th position (right to left).
template <typename S, typename OnMatch>
void forward_rows(const Problem<S>& p, const Columns& cols, std::size_t i0, std::size_t i1,
                  PrefixMax<S>& pm, OnMatch&& on_match) {
  for (std::size_t i = i0; i < i1; ++i) {
    if (p.a[i] == kAbsent) continue;
    const auto hits = positions(cols, p.a[i]);
    const S s = p.s[i];
    for (std::size_t h = hits.size(); h-- > 0;) {
      const S v = pm.below(hits[h]) + s;
      on_match(i, h, v);
      pm.raise(hits[h], v);
    }
  }
}

// H'(n, m) in linear memory.
template <typename S>
S last_value_sparse(const Problem<S>& p, const Columns& cols) {
  PrefixMax<S> pm(p.b.size());
  forward_rows(p, cols, 0, p.a.size(), pm, [](std::size_t, std::size_t, S) {});
  return pm.below(p.b.size());
}

// ---- The traceback over match chains, for skip_sequence == 0 and every
// gain s_i > 0 (the signature's own costs) -----------------------------------
// Let V(i,j) = H'(i-1,j-1) + s_i be the value of the match (a_i = b_j): the
// best chain of matches ending in it. From (i,j) with v = H'(i,j), the
// documented traceback (match, else insert, else delete) does this:
//   - v = 0: no match is optimal; it inserts columns j…1, then deletes rows.
//   - row i has a match at a column j' <= j with V = v: it inserts j…j'+1
//     and takes the largest such j' (every cell between holds v).
//   - otherwise it inserts down to L, the first column where row i reaches v,
//     deletes rows upward, and takes the match at column L in the nearest row
//     i' < i with V(i',L) = v. Because every gain is positive, two matches of
//     equal value are never strictly ordered in both row and column, so that
//     match is the leftmost one of value v in the nearest row above i that
//     has any match of value v.
// So only the values V of the matches are needed, each row is read once, and
// the work after the forward pass is linear in the number of matches.
//
// Memory: V of the matches in one block of rows at a time. When all matches
// do not fit kChainBudget values, the forward pass keeps its prefix maxima
// at the start of each block (blocks of about sqrt(matches · columns)
// matches), and the traceback recomputes the V of one block from there:
// twice the forward work, memory about 2·sqrt(matches · columns) values. The
// result is the same in both cases.

// V values held at once before the traceback works block by block (64 MiB of
// 32-bit scores).
constexpr std::size_t kChainBudget = std::size_t{1} << 24;

template <typename S>
class ChainTrace {
  // Rows whose scattered index entries are fetched ahead of their use: they
  // arrive while the rows before them are worked.
  static constexpr std::size_t kAhead = 8;

 public:
  ChainTrace(const Problem<S>& p, const Columns& cols, std::size_t budget)
      : p_(p), cols_(cols), m_(p.b.size()), pm_(m_) {
    // Only rows whose token the sequence has can match: the others (most of
    // a long signature) are only deleted.
    offset_.push_back(0);
    for (std::size_t i = 0; i < p.a.size(); ++i) {
      if (i + kAhead < p.a.size() && p.a[i + kAhead] != kAbsent) {
        __builtin_prefetch(cols.start.data() + p.a[i + kAhead]);
      }
      if (p.a[i] == kAbsent) continue;
      rows_.push_back(static_cast<std::uint32_t>(i));
      first_.push_back(cols.start[p.a[i]]);
      offset_.push_back(offset_.back() + (cols.start[p.a[i] + 1] - first_.back()));
    }
    const std::size_t n = rows_.size(), total = offset_[n];
    // Rows rows_[block_[b] … block_[b+1]) form block b; each block holds
    // about `per` matches (a single row may hold more).
    std::size_t per = total;
    if (total > budget) {
      per = std::max<std::size_t>(
          m_ + 1, static_cast<std::size_t>(std::sqrt(static_cast<double>(total) *
                                                     static_cast<double>(m_ + 1))));
    }
    block_.push_back(0);
    for (std::size_t k = 0; k < n; ++k) {
      if (offset_[k + 1] - offset_[block_.back()] > per && k > block_.back()) block_.push_back(k);
    }
    block_.push_back(n);
    const std::size_t blocks = block_.size() - 1;
    if (blocks == 1) {
      values_.resize(total);
      forward(0, n, true);
      score_ = pm_.below(m_);
      return;
    }
    start_rows_.resize((blocks - 1) * (m_ + 1));
    for (std::size_t b = 0; b < blocks; ++b) {
      if (b > 0) {
        std::copy(pm_.data().begin(), pm_.data().end(),
                  start_rows_.begin() + static_cast<std::ptrdiff_t>((b - 1) * (m_ + 1)));
      }
      forward(block_[b], block_[b + 1], false);
    }
    score_ = pm_.below(m_);
    load(blocks - 1);
  }

  // Appends the steps, first token first.
  void trace(std::vector<AlignStep>& out) {
    // Written last step first, then turned round in place.
    const std::size_t first = out.size();
    std::size_t i = p_.a.size(), j = m_;  // rows and columns left, 1-based
    std::size_t k = rows_.size();          // rows_[0 … k) lie above row i
    S v = score_;
    auto insert_down_to = [&](std::size_t to) {
      for (; j > to; --j) out.push_back({AlignOp::kInsert, 0, static_cast<std::uint32_t>(j - 1)});
    };
    auto delete_down_to = [&](std::size_t to) {
      for (; i > to; --i) out.push_back({AlignOp::kDelete, static_cast<std::uint32_t>(i - 1), 0});
    };
    auto match = [&](std::size_t kk, std::uint32_t q) {  // present row kk, column q (0-based)
      const std::size_t r = rows_[kk];
      delete_down_to(r + 1);
      out.push_back({AlignOp::kMatch, static_cast<std::uint32_t>(r), q});
      v -= p_.s[r];
      i = r;
      j = q;
      k = kk;
    };
    while (i > 0 && v > 0 && k > 0) {
      // Row i itself: its largest column <= j of value v.
      const std::size_t top = k - 1;
      if (rows_[top] == i - 1) {
        const auto hits = row_hits(top);
        const S* val = values(top);
        std::size_t h = static_cast<std::size_t>(
            std::lower_bound(hits.begin(), hits.end(), static_cast<std::uint32_t>(j)) - hits.begin());
        while (h-- > 0 && val[h] != v) {
        }
        if (h != static_cast<std::size_t>(-1)) {
          insert_down_to(hits[h] + std::size_t{1});
          match(top, hits[h]);
          continue;
        }
        --k;
      }
      // The nearest row above with a match of value v: its leftmost one.
      bool found = false;
      for (; k > 0 && !found; --k) {
        if (k > kAhead) __builtin_prefetch(cols_.pos.data() + first_[k - 1 - kAhead]);
        const auto hits = row_hits(k - 1);
        const S* val = values(k - 1);
        for (std::size_t h = 0; h < hits.size() && hits[h] < j; ++h) {
          if (val[h] == v) {
            insert_down_to(hits[h] + std::size_t{1});
            match(k - 1, hits[h]);
            found = true;
            break;
          }
        }
      }
      if (!found) break;  // unreachable: H'(i,j) = v > 0 is some match's value
      ++k;  // the loop's --k ran after match() set k
    }
    insert_down_to(0);
    delete_down_to(0);
    std::reverse(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
  }

 private:
  // The forward pass over present rows [k0, k1) from pm_; keeps V when `keep`.
  void forward(std::size_t k0, std::size_t k1, bool keep) {
    for (std::size_t k = k0; k < k1; ++k) {
      if (k + kAhead < k1) __builtin_prefetch(cols_.pos.data() + first_[k + kAhead]);
      const auto hits = row_hits(k);
      const S s = p_.s[rows_[k]];
      S* val = keep ? values_.data() + (offset_[k] - offset_[k0]) : nullptr;
      for (std::size_t h = hits.size(); h-- > 0;) {
        const S v = pm_.below(hits[h]) + s;
        if (val != nullptr) val[h] = v;
        pm_.raise(hits[h], v);
      }
    }
  }

  // Present row k's match columns, ascending.
  std::span<const std::uint32_t> row_hits(std::size_t k) const {
    return {cols_.pos.data() + first_[k], static_cast<std::size_t>(offset_[k + 1] - offset_[k])};
  }

  // Recomputes block b's V from the prefix maxima at its start.
  void load(std::size_t b) {
    if (b == 0) {
      std::fill(pm_.data().begin(), pm_.data().end(), S{0});
    } else {
      const auto from = start_rows_.begin() + static_cast<std::ptrdiff_t>((b - 1) * (m_ + 1));
      std::copy(from, from + static_cast<std::ptrdiff_t>(m_ + 1), pm_.data().begin());
    }
    values_.resize(offset_[block_[b + 1]] - offset_[block_[b]]);
    forward(block_[b], block_[b + 1], true);
    loaded_ = b;
  }

  // V of present row k's matches, in column order; rows are asked for bottom-up.
  const S* values(std::size_t k) {
    while (k < block_[loaded_]) load(loaded_ - 1);
    return values_.data() + (offset_[k] - offset_[block_[loaded_]]);
  }

  const Problem<S>& p_;
  const Columns& cols_;
  std::size_t m_;
  PrefixMax<S> pm_;                    // the forward pass's state
  std::vector<std::uint32_t> rows_;    // the rows whose token the sequence has
  std::vector<std::uint32_t> first_;   // present row k's columns start at cols_.pos[first_[k]]
  std::vector<std::size_t> offset_;    // present row k's matches: [offset_[k], offset_[k+1])
  std::vector<std::size_t> block_;     // blocks of present rows
  std::vector<S> start_rows_;          // pm_ before each block but the first
  std::vector<S> values_;              // V of the loaded block
  std::size_t loaded_ = 0;             // the block whose V values_ holds
  S score_ = 0;
};

// Builds the transformed problem. gain(i) = s_i; skip(i) = g_i.
template <typename S>
Problem<S> make_problem(Encoded&& e, std::span<const std::int32_t> weights,
                        const AlignmentCosts& costs) {
  Problem<S> p;
  p.a = std::move(e.sig);
  p.b = std::move(e.seq);
  p.c = static_cast<S>(costs.skip_sequence);
  p.alphabet = e.alphabet;
  p.s.resize(weights.size());
  for (std::size_t i = 0; i < weights.size(); ++i) {
    p.s[i] = static_cast<S>(weights[i]) + static_cast<S>(costs.match_bonus) +
             static_cast<S>(weights[i]) * static_cast<S>(costs.skip_signature_per_weight);
  }
  return p;
}

// True when every H' value fits comfortably in 32 bits.
bool fits_int32(std::span<const std::int32_t> weights, const AlignmentCosts& costs,
                std::size_t m) {
  std::int64_t bound = static_cast<std::int64_t>(m) * std::abs(std::int64_t{costs.skip_sequence});
  for (std::int32_t w : weights) {
    bound += std::int64_t{w} * (1 + std::abs(std::int64_t{costs.skip_signature_per_weight})) +
             std::abs(std::int64_t{costs.match_bonus});
  }
  return bound < (std::int64_t{1} << 30);
}

std::int64_t skip_total(std::span<const std::int32_t> weights, const AlignmentCosts& costs) {
  std::int64_t p = 0;
  for (std::int32_t w : weights) p += std::int64_t{w} * costs.skip_signature_per_weight;
  return p;
}

template <typename S>
std::int64_t score_only(const Problem<S>& p) {
  if (p.c == 0) return static_cast<std::int64_t>(last_value_sparse(p, index_columns(p.b, p.alphabet)));
  const std::size_t m = p.b.size();
  std::vector<S> row(m + 1), tmp(m + 1);
  last_row<S>(p.a.data(), p.s.data(), p.a.size(), p.b.data(), m, p.c, row.data(), tmp.data());
  return static_cast<std::int64_t>(row[m]);
}

template <typename S>
void trace(const Problem<S>& p, std::size_t chain_budget, std::vector<AlignStep>& out) {
  if (p.c == 0 && std::all_of(p.s.begin(), p.s.end(), [](S s) { return s > 0; })) {
    const Columns cols = index_columns(p.b, p.alphabet);
    ChainTrace<S>(p, cols, chain_budget).trace(out);
  } else {
    hirschberg(p, 0, p.a.size(), 0, p.b.size(), out);
  }
}

}  // namespace

namespace {

std::optional<Alignment> align_encoded(Encoded&& e, std::span<const std::int32_t> weights,
                                       std::span<const TokenKey> sequence, const AlignmentCosts& costs,
                                       std::size_t chain_budget, std::size_t max_matches) {
  if (matches_of(e) > max_matches) return std::nullopt;
  Alignment result;
  result.steps.reserve(e.sig.size() + sequence.size());
  if (fits_int32(weights, costs, sequence.size())) {
    trace(make_problem<std::int32_t>(std::move(e), weights, costs), chain_budget, result.steps);
  } else {
    trace(make_problem<std::int64_t>(std::move(e), weights, costs), chain_budget, result.steps);
  }
  for (const AlignStep& st : result.steps) {
    switch (st.op) {
      case AlignOp::kMatch: result.score += std::int64_t{weights[st.sig]} + costs.match_bonus; break;
      case AlignOp::kInsert: result.score -= costs.skip_sequence; break;
      case AlignOp::kDelete:
        result.score -= std::int64_t{weights[st.sig]} * costs.skip_signature_per_weight;
        break;
    }
  }
  return result;
}

}  // namespace

Alignment detail::align_with_chain_budget(std::span<const TokenKey> signature,
                                          std::span<const std::int32_t> weights,
                                          std::span<const TokenKey> sequence,
                                          const AlignmentCosts& costs, std::size_t chain_budget) {
  return *align_encoded(encode(signature, sequence), weights, sequence, costs, chain_budget,
                        std::numeric_limits<std::size_t>::max());
}

Alignment align(std::span<const TokenKey> signature, std::span<const std::int32_t> weights,
                std::span<const TokenKey> sequence, const AlignmentCosts& costs) {
  return detail::align_with_chain_budget(signature, weights, sequence, costs, kChainBudget);
}

std::optional<Alignment> align_within(std::span<const TokenKey> signature, std::span<const std::int32_t> weights,
                                      std::span<const TokenKey> sequence, const AlignmentCosts& costs,
                                      std::size_t max_matches) {
  return align_encoded(encode(signature, sequence), weights, sequence, costs, kChainBudget, max_matches);
}

std::size_t alignment_matches(std::span<const TokenKey> signature, std::span<const TokenKey> sequence) {
  return matches_of(encode(signature, sequence));
}

std::int64_t alignment_score(std::span<const TokenKey> signature,
                             std::span<const std::int32_t> weights,
                             std::span<const TokenKey> sequence, const AlignmentCosts& costs) {
  Encoded e = encode(signature, sequence);
  const std::int64_t h = fits_int32(weights, costs, sequence.size())
                             ? score_only(make_problem<std::int32_t>(std::move(e), weights, costs))
                             : score_only(make_problem<std::int64_t>(std::move(e), weights, costs));
  return h - skip_total(weights, costs);
}

std::int64_t matched_weight(std::span<const TokenKey> signature,
                            std::span<const std::int32_t> weights,
                            std::span<const TokenKey> sequence) {
  // A weighted LCS is the transformed problem with s_i = w_i and no costs.
  return alignment_score(signature, weights, sequence, AlignmentCosts{0, 0, 0});
}

}  // namespace verbd
