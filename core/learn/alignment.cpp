#include "core/learn/alignment.h"

#include <algorithm>
#include <limits>
#include <unordered_map>

namespace verbd {

namespace {

// Everything below works on a transformed problem that has only one gap cost.
// With P_i = sum of the first i signature skip costs g, H'(i,j) = H(i,j) + P_i
// turns the scoring into
//   H'(i,j) = max(H'(i-1,j),                       skip signature token: free
//                 H'(i-1,j-1) + s_i  if a_i == b_j, match: s_i = m_i + g_i
//                 H'(i,j-1) - c)                    insert sequence token
// with H'(0,j) = -c*j and H'(i,0) = 0, and the true score is H'(n,m) - P_n.

constexpr std::uint32_t kAbsent = std::numeric_limits<std::uint32_t>::max();

struct Encoded {
  std::vector<std::uint32_t> sig, seq;
  std::uint32_t alphabet = 0;  // sequence symbols are 0 .. alphabet-1
};

// Maps tokens to small dense symbols so the inner loops compare 32-bit
// integers; signature tokens the sequence lacks get kAbsent (never equal).
Encoded encode(std::span<const TokenKey> sig, std::span<const TokenKey> seq) {
  std::unordered_map<TokenKey, std::uint32_t> ids;
  ids.reserve(seq.size());
  Encoded e;
  e.seq.reserve(seq.size());
  for (TokenKey t : seq) {
    auto [it, _] = ids.try_emplace(t, static_cast<std::uint32_t>(ids.size()));
    e.seq.push_back(it->second);
  }
  e.alphabet = static_cast<std::uint32_t>(ids.size());
  e.sig.reserve(sig.size());
  for (TokenKey t : sig) {
    auto it = ids.find(t);
    e.sig.push_back(it == ids.end() ? kAbsent : it->second);
  }
  return e;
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
// With no insertion cost every row of H' is non-decreasing in j, and row i
// differs from row i-1 only after the columns where b_j == a_i. So a row is
// updated by visiting its matches, right to left, and raising the run of
// cells after each match that lies below the match's value. The work is the
// number of matches plus the number of cells that change — on Kerr's data
// about 5 % of the matrix.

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

// The positions of symbol x inside [j0, j1).
std::span<const std::uint32_t> positions_in(const Columns& c, std::uint32_t x, std::size_t j0,
                                            std::size_t j1) {
  const std::uint32_t* first = c.pos.data() + c.start[x];
  const std::uint32_t* last = c.pos.data() + c.start[x + 1];
  const std::uint32_t* lo = std::lower_bound(first, last, static_cast<std::uint32_t>(j0));
  const std::uint32_t* hi = std::lower_bound(lo, last, static_cast<std::uint32_t>(j1));
  return {lo, static_cast<std::size_t>(hi - lo)};
}

// Raises row[k..] to v where it is lower (row non-decreasing); calls
// on_change(j, old) for each raised cell.
template <typename S, typename OnChange>
inline void raise_run(S* row, std::size_t m, std::size_t k, S v, OnChange&& on_change) {
  for (std::size_t j = k; j <= m && row[j] < v; ++j) {
    on_change(j, row[j]);
    row[j] = v;
  }
}

// The last row of H' over rows [i0,i1) and columns [j0,j1), in linear
// memory. reverse: the problem read backwards (rows i1-1 … i0, columns
// j1-1 … j0), for Hirschberg's backward half.
template <typename S>
void last_row_sparse(const Problem<S>& p, const Columns& cols, std::size_t i0, std::size_t i1,
                     std::size_t j0, std::size_t j1, bool reverse, S* row) {
  const std::size_t m = j1 - j0;
  std::fill(row, row + m + 1, S{0});
  auto nothing = [](std::size_t, S) {};
  for (std::size_t r = 0; r < i1 - i0; ++r) {
    const std::size_t i = reverse ? i1 - 1 - r : i0 + r;
    if (p.a[i] == kAbsent) continue;
    const S si = p.s[i];
    const auto hits = positions_in(cols, p.a[i], j0, j1);
    if (!reverse) {
      for (std::size_t h = hits.size(); h-- > 0;) {  // right to left: reads stay unraised
        const std::size_t k = hits[h] - j0 + 1;
        raise_run(row, m, k, row[k - 1] + si, nothing);
      }
    } else {
      for (std::uint32_t q : hits) {  // reversed column k = j1 - q, right to left
        const std::size_t k = j1 - q;
        raise_run(row, m, k, row[k - 1] + si, nothing);
      }
    }
  }
}

// Fills the block [i0,i1) x [j0,j1) keeping an undo log of every raised
// cell, then traces back by undoing rows (preference: match, insert,
// delete). Returns false, appending nothing, when the log would exceed
// max_log entries.
template <typename S>
bool trace_sparse(const Problem<S>& p, const Columns& cols, std::size_t i0, std::size_t i1,
                  std::size_t j0, std::size_t j1, std::size_t max_log,
                  std::vector<AlignStep>& out) {
  const std::size_t n = i1 - i0, m = j1 - j0;
  struct Undo {
    std::uint32_t j;
    S old;
  };
  // Reused across calls: a fresh multi-megabyte log per alignment would cost
  // more in page faults than the alignment itself.
  thread_local std::vector<Undo> log;
  log.clear();
  log.reserve(max_log + m + 1);  // at most one run past the limit; never a doubling
  std::vector<std::size_t> seg(n + 1, 0);  // row r's entries: [seg[r], seg[r+1])
  std::vector<S> cur(m + 1, S{0});
  bool overflow = false;
  for (std::size_t r = 0; r < n && !overflow; ++r) {
    seg[r] = log.size();
    const std::size_t i = i0 + r;
    if (p.a[i] == kAbsent) continue;
    const S si = p.s[i];
    const auto hits = positions_in(cols, p.a[i], j0, j1);
    for (std::size_t h = hits.size(); h-- > 0;) {
      const std::size_t k = hits[h] - j0 + 1;
      raise_run(cur.data(), m, k, cur[k - 1] + si, [&](std::size_t j, S old) {
        log.push_back({static_cast<std::uint32_t>(j), old});
      });
      if (log.size() > max_log) {
        overflow = true;
        break;
      }
    }
  }
  if (overflow) return false;
  seg[n] = log.size();
  // cur = H'(i,·), prev = H'(i-1,·); undoing row r restores row r-1.
  auto undo = [&](std::vector<S>& v, std::size_t r) {
    for (std::size_t e = seg[r + 1]; e-- > seg[r];) v[log[e].j] = log[e].old;
  };
  std::vector<S> prev = cur;
  if (n > 0) undo(prev, n - 1);
  auto move_up = [&](std::size_t i) {  // from row i to row i-1
    for (std::size_t e = seg[i - 1]; e < seg[i]; ++e) cur[log[e].j] = prev[log[e].j];
    if (i >= 2) undo(prev, i - 2);
  };
  std::vector<AlignStep> rev;
  rev.reserve(n + m);
  std::size_t i = n, j = m;
  while (i > 0 || j > 0) {
    if (i == 0) {
      rev.push_back({AlignOp::kInsert, 0, static_cast<std::uint32_t>(j0 + j - 1)});
      --j;
      continue;
    }
    const std::uint32_t ai = p.a[i0 + i - 1];
    if (j > 0 && ai != kAbsent && p.b[j0 + j - 1] == ai && cur[j] == prev[j - 1] + p.s[i0 + i - 1]) {
      rev.push_back({AlignOp::kMatch, static_cast<std::uint32_t>(i0 + i - 1),
                     static_cast<std::uint32_t>(j0 + j - 1)});
      move_up(i);
      --i;
      --j;
    } else if (j > 0 && cur[j] == cur[j - 1]) {
      rev.push_back({AlignOp::kInsert, 0, static_cast<std::uint32_t>(j0 + j - 1)});
      --j;
    } else {
      rev.push_back({AlignOp::kDelete, static_cast<std::uint32_t>(i0 + i - 1), 0});
      move_up(i);
      --i;
    }
  }
  out.insert(out.end(), rev.rbegin(), rev.rend());
  return true;
}

// The undo log of one block holds at most this many cells (8 MiB at 32-bit
// scores); larger blocks are split Hirschberg-style first.
constexpr std::size_t kMaxUndoLog = std::size_t{1} << 20;

template <typename S>
void hirschberg_sparse(const Problem<S>& p, const Columns& cols, std::size_t i0, std::size_t i1,
                       std::size_t j0, std::size_t j1, std::vector<AlignStep>& out) {
  const std::size_t n = i1 - i0, m = j1 - j0;
  // A single row changes at most m cells: its log always fits in linear memory.
  if (trace_sparse(p, cols, i0, i1, j0, j1, n <= 1 ? m + 1 : kMaxUndoLog, out)) return;
  const std::size_t mid = i0 + n / 2;
  std::vector<S> fwd(m + 1), bwd(m + 1);
  last_row_sparse(p, cols, i0, mid, j0, j1, false, fwd.data());
  last_row_sparse(p, cols, mid, i1, j0, j1, true, bwd.data());
  std::size_t best_k = 0;
  S best = std::numeric_limits<S>::min();
  for (std::size_t k = 0; k <= m; ++k) {
    if (fwd[k] + bwd[m - k] > best) {
      best = fwd[k] + bwd[m - k];
      best_k = k;
    }
  }
  hirschberg_sparse(p, cols, i0, mid, j0, j0 + best_k, out);
  hirschberg_sparse(p, cols, mid, i1, j0 + best_k, j1, out);
}

// Builds the transformed problem. gain(i) = s_i; skip(i) = g_i.
template <typename S>
Problem<S> make_problem(const Encoded& e, std::span<const std::int32_t> weights,
                        const AlignmentCosts& costs) {
  Problem<S> p;
  p.a = e.sig;
  p.b = e.seq;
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
  const std::size_t m = p.b.size();
  std::vector<S> row(m + 1);
  if (p.c == 0) {
    last_row_sparse(p, index_columns(p.b, p.alphabet), 0, p.a.size(), 0, m, false, row.data());
  } else {
    std::vector<S> tmp(m + 1);
    last_row<S>(p.a.data(), p.s.data(), p.a.size(), p.b.data(), m, p.c, row.data(), tmp.data());
  }
  return static_cast<std::int64_t>(row[m]);
}

template <typename S>
void trace(const Problem<S>& p, std::vector<AlignStep>& out) {
  if (p.c == 0) {
    hirschberg_sparse(p, index_columns(p.b, p.alphabet), 0, p.a.size(), 0, p.b.size(), out);
  } else {
    hirschberg(p, 0, p.a.size(), 0, p.b.size(), out);
  }
}

}  // namespace

Alignment align(std::span<const TokenKey> signature, std::span<const std::int32_t> weights,
                std::span<const TokenKey> sequence, const AlignmentCosts& costs) {
  const Encoded e = encode(signature, sequence);
  Alignment result;
  result.steps.reserve(signature.size() + sequence.size());
  if (fits_int32(weights, costs, sequence.size())) {
    trace(make_problem<std::int32_t>(e, weights, costs), result.steps);
  } else {
    trace(make_problem<std::int64_t>(e, weights, costs), result.steps);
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

std::int64_t alignment_score(std::span<const TokenKey> signature,
                             std::span<const std::int32_t> weights,
                             std::span<const TokenKey> sequence, const AlignmentCosts& costs) {
  const Encoded e = encode(signature, sequence);
  const std::int64_t h = fits_int32(weights, costs, sequence.size())
                             ? score_only(make_problem<std::int32_t>(e, weights, costs))
                             : score_only(make_problem<std::int64_t>(e, weights, costs));
  return h - skip_total(weights, costs);
}

std::int64_t matched_weight(std::span<const TokenKey> signature,
                            std::span<const std::int32_t> weights,
                            std::span<const TokenKey> sequence) {
  // A weighted LCS is the transformed problem with s_i = w_i and no costs.
  return alignment_score(signature, weights, sequence, AlignmentCosts{0, 0, 0});
}

}  // namespace verbd
