// The classifier measures every stored signature with today's test-time
// options (default_signature_options), whatever the stored body was trained
// with: a signature an older verbd stored at test-time fraction 0.5 is served
// at today's fraction, as classify-cv measures it.
#include "api/classifier.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/learn/training.h"
#include "core/qual/relational_trace.h"
#include "storage/store_fixture.h"

namespace verbd::api {
namespace {

class ClassifierTest : public storage::testing::StoreTest {};

RelationalTrace trace(bool with_r) {
  RelationalTrace t;
  t.fluents = {{"P(agent)", 0, 2}, {"Q(agent)", 3, 5}};
  if (with_r) t.fluents.push_back({"R(agent)", 6, 8});
  t.length = with_r ? 8 : 5;
  return t;
}

TEST_F(ClassifierTest, AStoredSignatureIsMeasuredWithTodaysTestTimeOptions) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  // Three traces without R and one with it: R's tokens weigh 1 of 4, kept
  // at today's fraction 0.25 and pruned at the old 0.5.
  const std::vector<RelationalTrace> traces = {trace(false), trace(false), trace(false), trace(true)};
  std::vector<std::int64_t> ids;
  for (const auto& t : traces) {
    storage::NewDemonstration d;
    d.label = Label::kSuccess;
    d.binding = {{"agent", "agent"}};
    d.trace_format = "fluents";
    d.trace_json = "{}";
    d.relational = t;
    auto added = store_->add_demonstration("go", d, std::nullopt);
    ASSERT_TRUE(added.ok()) << added.error().describe();
    ids.push_back(added->id);
  }
  SignatureOptions old = default_signature_options();
  old.test_fraction = 0.5;
  ASSERT_NE(old.test_fraction, default_signature_options().test_fraction);
  SymbolTable symbols;
  Signature sig(old);
  for (const auto& t : traces) sig.update(sequence_of(t, symbols));
  const auto verb = store_->get_verb("go");
  ASSERT_TRUE(store_->write_models(verb->id, verb->changes, {{ModelKind::kSignature, sig.to_json(symbols).dump(), ids}}).ok());

  const auto query = sequence_of(trace(true), symbols);
  const SignatureView today = sig.view(default_signature_options().test_fraction);
  const double expected = SignatureView(today.keys(), today.weights(), default_signature_options().distance).distance(query);
  const double stored_options = sig.view().distance(query);
  ASSERT_NE(expected, stored_options) << "the two fractions must differ on this query";

  Classifier classifier(*store_);
  const auto r = classifier.classify(trace(true), {}, "signature", 10);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  ASSERT_EQ(r->ranking.size(), 1u);
  EXPECT_DOUBLE_EQ(r->ranking[0].distance, expected);
}

}  // namespace
}  // namespace verbd::api
