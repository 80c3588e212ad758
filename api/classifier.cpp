#include "api/classifier.h"

#include <algorithm>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "core/learn/token_counts.h"

#include "core/learn/training.h"
#include "core/qual/relational_trace.h"
#include "storage/codecs.h"

namespace verbd::api {

namespace {
// An id no stored symbol has: query propositions unknown to every model map
// here, so their tokens never match a signature token.
constexpr PropId kUnknownProp = static_cast<PropId>(SymbolTable::kMaxSymbols - 1);
}  // namespace

struct Classifier::Snapshot {
  std::uint64_t generation = 0;
  SymbolTable symbols;  // of the signatures; read-only once built
  struct Entry {
    std::string verb;
    std::int64_t version = 0;
    SignatureView view;
    TokenCounts counts;  // of the view's tokens
  };
  std::vector<Entry> signatures;  // by verb name
  std::vector<std::string> all_verbs;

  // k-NN data, built on first use (under knn_once) with its own table.
  mutable std::once_flag knn_once;
  mutable std::optional<Error> knn_error;
  mutable SymbolTable knn_symbols;
  mutable std::vector<std::pair<std::string, std::vector<TokenKey>>> knn_data;
  mutable KnnModel knn_default;  // every verb, default k
  mutable std::map<std::string, TokenCounts> knn_counts;  // by verb, of its stored sequences
};

Result<std::shared_ptr<const Classifier::Snapshot>> Classifier::snapshot() {
  Error failed;
  auto snap = cache_.get([&] { return store_.models_generation(); }, [&]() -> std::shared_ptr<const Snapshot> {
    auto built = build_snapshot();
    if (!built) {
      failed = built.error();
      return nullptr;
    }
    return std::move(built).value();
  });
  if (!snap) return failed;
  return snap;
}

Result<std::shared_ptr<const Classifier::Snapshot>> Classifier::build_snapshot() {
  auto snap = std::make_shared<Snapshot>();
  snap->generation = store_.models_generation();  // read before the models: a later write makes it stale
  auto verbs = store_.list_verbs();
  auto models = store_.list_models(ModelKind::kSignature);
  if (!verbs || !models) return !verbs ? verbs.error() : models.error();
  for (const auto& v : *verbs) snap->all_verbs.push_back(v.name);
  for (const auto& m : *models) {
    auto sig = Signature::from_json_text(m.body, snap->symbols);
    if (!sig) return Error{ErrorCode::kInternal, "the stored signature of verb '" + m.verb + "' cannot be read"};
    // Measured with today's test-time options, whatever a stored body was
    // trained with: what classify-cv measures is what is served.
    const SignatureOptions today = default_signature_options();
    const SignatureView view = sig->view(today.test_fraction);
    snap->signatures.push_back({m.verb, m.version, SignatureView(view.keys(), view.weights(), today.distance),
                                TokenCounts(std::span<const TokenKey>(view.keys()))});
  }
  return std::shared_ptr<const Snapshot>(std::move(snap));
}

namespace {

// The query's sequence in the ids of `table` (unknown propositions → kUnknownProp).
std::vector<TokenKey> sequence_in(const RelationalTrace& query, const SymbolTable& table,
                                  const SequenceOptions& options = {}) {
  SymbolTable local;
  const auto seq = sequence_of(query, local, options);
  std::vector<PropId> map(local.size());
  for (PropId i = 0; i < local.size(); ++i) map[i] = table.find(local.name(i)).value_or(kUnknownProp);
  std::vector<TokenKey> out;
  out.reserve(seq.size());
  for (TokenKey k : seq) {
    auto t = AllenToken::from_key(k);
    t.first = map[t.first];
    t.second = map[t.second];
    out.push_back(t.key());
  }
  return out;
}

}  // namespace

Result<Classification> Classifier::classify(const RelationalTrace& query, const std::vector<std::string>& verbs,
                                            const std::string& method, std::int32_t k, std::size_t max_work) {
  auto snapshot_or = snapshot();
  if (!snapshot_or) return snapshot_or.error();
  const std::shared_ptr<const Snapshot> snap = std::move(snapshot_or).value();
  for (std::size_t i = 0; i < verbs.size(); ++i) {
    if (std::find(snap->all_verbs.begin(), snap->all_verbs.end(), verbs[i]) == snap->all_verbs.end()) {
      return Error{ErrorCode::kNotFound, "no verb named '" + verbs[i] + "'", "verbs[" + std::to_string(i) + "]"};
    }
  }
  auto wanted = [&](const std::string& v) {
    return verbs.empty() || std::find(verbs.begin(), verbs.end(), v) != verbs.end();
  };
  Classification c;
  c.method = method;
  auto sum = [](std::size_t a, std::size_t b) {
    return a > std::numeric_limits<std::size_t>::max() - b ? std::numeric_limits<std::size_t>::max() : a + b;
  };
  if (method == "signature") {
    const auto seq = sequence_in(query, snap->symbols);
    c.sequence_length = seq.size();
    const TokenCounts q{std::span<const TokenKey>(seq)};
    for (const auto& e : snap->signatures) {
      if (wanted(e.verb)) c.work = sum(c.work, e.counts.matches(q));
    }
    if (c.work > max_work) {
      c.over_limit = true;
      return c;
    }
    for (const auto& e : snap->signatures) {
      if (!wanted(e.verb)) continue;
      c.ranking.push_back({e.verb, e.view.distance(seq), std::nullopt, e.version});
    }
    std::sort(c.ranking.begin(), c.ranking.end(), [](const RankedVerb& a, const RankedVerb& b) {
      return a.distance != b.distance ? a.distance < b.distance : a.verb < b.verb;
    });
  } else {
    std::call_once(snap->knn_once, [&] {
      for (const auto& v : snap->all_verbs) {
        auto traces = store_.training_traces(v);
        if (!traces) {
          snap->knn_error = traces.error();
          return;
        }
        for (const auto& [id, t] : *traces) {
          snap->knn_data.emplace_back(v, sequence_of(t, snap->knn_symbols, default_knn_sequence_options()));
        }
      }
      for (const auto& [v, seq] : snap->knn_data) snap->knn_default.add(v, seq);
      std::map<std::string, std::vector<std::span<const TokenKey>>> by_verb;
      for (const auto& [v, seq] : snap->knn_data) by_verb[v].emplace_back(seq);
      for (const auto& [v, seqs] : by_verb) snap->knn_counts.emplace(v, TokenCounts(seqs));
    });
    if (snap->knn_error) return *snap->knn_error;
    const auto seq = sequence_in(query, snap->knn_symbols, default_knn_sequence_options());
    c.sequence_length = seq.size();
    // The LCS indexes the query: each stored token costs at most the query's
    // words, or its occurrences there when fewer (core/learn/lcs.h).
    const TokenCounts q{std::span<const TokenKey>(seq)};
    const std::size_t words = seq.size() / 64 + 1;
    for (const auto& [v, counts] : snap->knn_counts) {
      if (wanted(v)) c.work = sum(c.work, counts.matches(q, words));
    }
    if (c.work > max_work) {
      c.over_limit = true;
      return c;
    }
    std::vector<ClassScore> scores;
    if (verbs.empty() && k == KnnOptions{}.k) {
      scores = snap->knn_default.classify(seq);
    } else {
      KnnModel model(KnnOptions{k});
      for (const auto& [v, s] : snap->knn_data)
        if (wanted(v)) model.add(v, s);
      scores = model.classify(seq);
    }
    for (const auto& s : scores) c.ranking.push_back({s.label, s.nearest, s.votes, 0});
  }
  if (c.ranking.empty()) {
    return Error{ErrorCode::kConflict,
                 "no verb asked for has a trained model yet: upload demonstrations labelled success first",
                 verbs.empty() ? "" : "verbs"};
  }
  return c;
}

}  // namespace verbd::api
