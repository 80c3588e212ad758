// SqliteStore on a failing disk (tests/support/fault_vfs.h): a write whose
// disk write or fsync fails, at every point of its transaction, or a disk
// that is full. The failing write reports an error (kUnavailable naming
// kStorageFull for a full disk, kInternal for an I/O error), reads go on,
// the writer goes on with the next write, and after reopening every
// acknowledged write is there, the file passes PRAGMA integrity_check and
// the stored signature is the one its acknowledged successes train.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "storage/sqlite_store.h"
#include "support/fault_vfs.h"
#include "support/integrity.h"

namespace verbd::storage {
namespace {

using testing::FaultVfs;
using testing::integrity_check;

class FaultTest : public ::testing::Test {
 protected:
  void SetUp() override {
    vfs().reset();
    dir_ = std::filesystem::temp_directory_path() /
           ("verbd-fault-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "f.db").string();
    auto s = SqliteStore::open({path_, 2000, FaultVfs::kName});
    ASSERT_TRUE(s.ok()) << s.error().message;
    store_ = std::move(s).value();
    ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  }
  void TearDown() override {
    vfs().reset();
    store_.reset();
    std::filesystem::remove_all(dir_);
  }
  static FaultVfs& vfs() { return FaultVfs::instance(); }

  // A success demonstration of `n` fluents; `seed` varies its propositions.
  static NewDemonstration demo(int n, int seed) {
    NewDemonstration d;
    d.label = Label::kSuccess;
    d.binding = {{"agent", "r2"}};
    d.trace_format = "fluents";
    d.trace_json = "{\"pad\":\"" + std::string(static_cast<std::size_t>(n) * 40, 'x') + "\"}";
    for (int k = 0; k < n; ++k) {
      d.relational.fluents.push_back({"P" + std::to_string((k + seed) % 5) + "(r2)", k, k + 2});
    }
    d.relational.length = n + 2;
    return d;
  }

  // Adds `d`; remembers it when the store acknowledged it.
  Result<Demonstration> add(const NewDemonstration& d) {
    auto r = store_->add_demonstration("go", d, std::nullopt);
    if (r.ok()) acked_.emplace_back(r->id, d);
    return r;
  }

  // The reads a client makes while writes fail.
  void expect_reads_served() {
    EXPECT_TRUE(store_->get_verb("go").ok());
    auto list = store_->list_demonstrations("go", Page{500, 0});
    ASSERT_TRUE(list.ok()) << list.error().message;
    EXPECT_EQ(list->items.size(), acked_.size());
    EXPECT_TRUE(store_->ping().ok());
  }

  // Closes the store and checks the file on the default VFS: integrity,
  // every acknowledged demonstration, nothing else, and the signature.
  void expect_durable() {
    store_.reset();
    EXPECT_EQ(integrity_check(path_), "ok");

    auto s = SqliteStore::open({path_, 2000});
    ASSERT_TRUE(s.ok()) << s.error().message;
    auto list = (*s)->list_demonstrations("go", Page{500, 0});
    ASSERT_TRUE(list.ok());
    ASSERT_EQ(list->items.size(), acked_.size());
    std::vector<RelationalTrace> lifted;
    for (std::size_t i = 0; i < acked_.size(); ++i) {
      EXPECT_EQ(list->items[i].id, acked_[i].first);
      EXPECT_EQ(list->items[i].fluents,
                static_cast<std::int64_t>(acked_[i].second.relational.fluents.size()));
      lifted.push_back(lift(acked_[i].second.relational, acked_[i].second.binding));
    }
    if (lifted.empty()) return;
    SymbolTable symbols;
    auto m = (*s)->get_model("go", ModelKind::kSignature);
    ASSERT_TRUE(m.ok()) << m.error().message;
    EXPECT_EQ(nlohmann::json::parse(m->body).dump(),
              train_signature(lifted, symbols).to_json(symbols).dump());
  }

  std::filesystem::path dir_;
  std::string path_;
  std::unique_ptr<SqliteStore> store_;
  std::vector<std::pair<std::int64_t, NewDemonstration>> acked_;
};

TEST_F(FaultTest, AFailedFsyncFailsTheWriteAndTheNextWriteSucceeds) {
  ASSERT_TRUE(add(demo(6, 0)).ok());
  vfs().fail_nth_sync(1);
  auto failed = add(demo(6, 1));
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(vfs().faults(), 1);
  EXPECT_EQ(failed.error().code, ErrorCode::kInternal) << failed.error().message;
  ASSERT_TRUE(store_->write_fault().has_value());
  expect_reads_served();
  ASSERT_TRUE(add(demo(6, 2)).ok());
  EXPECT_FALSE(store_->write_fault().has_value());
  expect_durable();
}

// Every disk write, then every fsync, of one upload in turn fails once.
TEST_F(FaultTest, AWriteOrFsyncFailingAtAnyPointLosesNoAcknowledgedWrite) {
  ASSERT_TRUE(add(demo(8, 0)).ok());
  vfs().reset();
  ASSERT_TRUE(add(demo(8, 1)).ok());
  const int writes = vfs().writes();
  const int syncs = vfs().syncs();
  ASSERT_GT(writes, 0);
  ASSERT_GT(syncs, 0);
  int failures = 0;
  for (int n = 1; n <= writes + 1; ++n) {
    vfs().fail_nth_write(n);
    if (!add(demo(8, n)).ok()) ++failures;
    vfs().fail_nth_write(0);
    ASSERT_TRUE(add(demo(3, n)).ok()) << "the write after a failed write " << n;
  }
  for (int n = 1; n <= syncs + 1; ++n) {
    vfs().fail_nth_sync(n);
    if (!add(demo(8, n)).ok()) ++failures;
    vfs().fail_nth_sync(0);
    ASSERT_TRUE(add(demo(3, n)).ok()) << "the write after a failed sync " << n;
  }
  EXPECT_GT(failures, 0);
  expect_reads_served();
  expect_durable();
}

TEST_F(FaultTest, EveryWriteFailsWhileTheDiskFailsAndWritesResumeAfter) {
  ASSERT_TRUE(add(demo(6, 0)).ok());
  vfs().fail_all_syncs(true);
  for (int i = 0; i < 3; ++i) {
    auto r = add(demo(6, i));
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::kInternal);
    expect_reads_served();
  }
  vfs().fail_all_syncs(false);
  vfs().fail_all_writes(true);
  EXPECT_FALSE(add(demo(6, 4)).ok());
  EXPECT_FALSE(store_->set_label(acked_[0].first, Label::kViolation).ok());
  expect_reads_served();
  vfs().fail_all_writes(false);
  ASSERT_TRUE(add(demo(6, 5)).ok());
  expect_durable();
}

TEST_F(FaultTest, AFullDiskRefusesWritesServesReadsAndRecoversWhenSpaceReturns) {
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(add(demo(20, i)).ok());
  vfs().set_disk_full(true);
  int refused = 0;
  for (int i = 0; i < 40 && refused < 3; ++i) {
    auto r = add(demo(200, i));
    if (r.ok()) continue;  // it fitted in space the files already had
    ++refused;
    EXPECT_EQ(r.error().code, ErrorCode::kUnavailable) << r.error().message;
    EXPECT_EQ(r.error().where, kStorageFull);
    ASSERT_TRUE(store_->write_fault().has_value());
    EXPECT_EQ(store_->write_fault()->where, kStorageFull);
    expect_reads_served();
  }
  EXPECT_EQ(refused, 3);
  EXPECT_FALSE(store_->create_verb("meet", {"agent", "other"}, std::nullopt).ok());
  vfs().set_disk_full(false);
  ASSERT_TRUE(add(demo(200, 99)).ok());
  EXPECT_FALSE(store_->write_fault().has_value());
  EXPECT_TRUE(store_->create_verb("meet", {"agent", "other"}, std::nullopt).ok());
  expect_durable();
}

}  // namespace
}  // namespace verbd::storage
