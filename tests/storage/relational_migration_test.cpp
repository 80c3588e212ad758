// Migration 7 (issue #16): a version-6 file, whose relational forms are JSON
// text, opens as the current version with every relational form a BLOB in
// the binary form; every demonstration reads back equal and every training
// read (the whole input of every model) is the same; ids are not reused; a
// row that does not decode refuses the file and leaves it at version 6.
#include <gtest/gtest.h>

#include "store_fixture.h"

namespace verbd::storage {
namespace {

using testing::StoreTest;

class RelationalMigrationTest : public StoreTest {
 protected:
  void SetUp() override {
    VERBD_SQLITE_ONLY("migration 7 of a version-6 SQLite file (relational forms from JSON text to BLOBs)");
    StoreTest::SetUp();
    ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
    verb_ = store_->get_verb("go")->id;
  }
  std::int64_t add(NewDemonstration d) {
    auto r = store_->add_demonstration("go", d, std::nullopt);
    EXPECT_TRUE(r.ok()) << r.error().message;
    return r.ok() ? r->id : 0;
  }
  // Everything the store says about the verb's demonstrations and training.
  struct Seen {
    std::vector<Demonstration> demos;
    std::vector<std::pair<std::int64_t, RelationalTrace>> traces;
    std::vector<std::tuple<std::int64_t, std::optional<Label>, RelationalTrace, std::optional<std::string>>> delta;
  };
  Seen seen(const std::vector<std::int64_t>& ids) {
    Seen s;
    for (const auto id : ids) {
      auto d = store_->get_demonstration(id, true);
      EXPECT_TRUE(d.ok()) << d.error().message;
      if (d.ok()) s.demos.push_back(*d);
    }
    auto t = store_->training_traces("go");
    EXPECT_TRUE(t.ok());
    if (t.ok()) s.traces = *t;
    auto delta = store_->training_delta(verb_, 0);
    EXPECT_TRUE(delta.ok());
    if (delta.ok())
      for (const auto& c : delta->changed) s.delta.emplace_back(c.id, c.label, c.lifted, c.excluded);
    return s;
  }

  std::int64_t verb_ = 0;
};

void expect_same(const Demonstration& a, const Demonstration& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.label, b.label);
  EXPECT_EQ(a.binding, b.binding);
  EXPECT_EQ(a.trace_json, b.trace_json);
  EXPECT_EQ(a.relational, b.relational);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.fluents, b.fluents);
  EXPECT_EQ(a.change, b.change);
  EXPECT_EQ(a.created_at, b.created_at);
}

TEST_F(RelationalMigrationTest, AVersion6FileIsConvertedAndReadsBackTheSame) {
  std::vector<std::int64_t> ids;
  ids.push_back(add(demo(Label::kSuccess, 5)));
  ids.push_back(add(demo(Label::kSuccess, 9, "r3")));
  ids.push_back(add(demo(Label::kViolation, 4)));
  ids.push_back(add(demo(std::nullopt, 3)));
  NewDemonstration unicode = demo(Label::kSuccess, 2, "röbot");
  unicode.relational.fluents.push_back({"Nähe(röbot,家)", 0, 1});
  ids.push_back(add(unicode));
  NewDemonstration empty = demo(Label::kSuccess, 0);
  empty.relational = {};
  ids.push_back(add(empty));
  const auto gone = add(demo(Label::kSuccess, 2));
  ASSERT_TRUE(store_->delete_demonstration(gone).ok());
  const Seen before = seen(ids);
  ASSERT_EQ(before.demos.size(), ids.size());
  ASSERT_EQ(before.delta.size(), 5u);
  store_.reset();

  downgrade_to_v6();
  EXPECT_EQ(count_on_file("SELECT count(*) FROM demonstrations WHERE typeof(relational) = 'text' "
                          "AND relational LIKE '{\"fluents\":%'"),
            static_cast<std::int64_t>(ids.size()));
  reopen();
  ASSERT_EQ(store_->stats()->schema_version, SqliteStore::kSchemaVersion);

  const Seen after = seen(ids);
  ASSERT_EQ(after.demos.size(), before.demos.size());
  for (std::size_t i = 0; i < ids.size(); ++i) expect_same(after.demos[i], before.demos[i]);
  EXPECT_EQ(after.traces, before.traces);
  EXPECT_EQ(after.delta, before.delta);
  // The ids AUTOINCREMENT handed out stay used.
  EXPECT_GT(add(demo(Label::kSuccess, 2)), gone);
  store_.reset();
  EXPECT_EQ(count_on_file("SELECT count(*) FROM demonstrations WHERE typeof(relational) <> 'blob'"), 0);
  // Its two indexes stay through migration 7; migration 8 adds three, one per list filter.
  EXPECT_EQ(count_on_file("SELECT count(*) FROM pragma_index_list('demonstrations') WHERE name IN "
                          "('demonstrations_by_verb', 'demonstrations_by_change', 'demonstrations_by_label', "
                          "'demonstrations_by_source', 'demonstrations_by_label_source')"),
            5);
  EXPECT_EQ(count_on_file("SELECT count(*) FROM pragma_index_list('demonstrations')"), 5);
}

TEST_F(RelationalMigrationTest, ARowThatDoesNotDecodeRefusesTheFileAndLeavesItAtVersion6) {
  const auto id = add(demo(Label::kSuccess, 3));
  store_.reset();
  downgrade_to_v6();
  exec_on_file("UPDATE demonstrations SET relational = '{\"length\":3}' WHERE id = " + std::to_string(id));
  auto s = SqliteStore::open({path_, 2000});
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInternal);
  EXPECT_NE(s.error().message.find("demonstration " + std::to_string(id)), std::string::npos) << s.error().message;
  EXPECT_EQ(count_on_file("PRAGMA user_version"), 6);
  EXPECT_EQ(count_on_file("SELECT count(*) FROM demonstrations WHERE typeof(relational) = 'text'"), 1);
}

}  // namespace
}  // namespace verbd::storage
