// SqliteStore on a failing disk (tests/support/fault_vfs.h): a write whose
// disk write or fsync fails, at every point of its transaction, or a disk
// that is full. The failing write reports an error (kUnavailable naming
// kStorageFull for a full disk, kInternal for an I/O error), reads go on,
// the writer goes on with the next write, and after reopening every
// acknowledged write is there, the file passes PRAGMA integrity_check and
// the training read (what the trainer builds the next models from) holds
// exactly the acknowledged successes, each counted once.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <iostream>

#include <algorithm>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <mutex>
#include <thread>

#include "storage/sqlite_store.h"
#include "support/fault_vfs.h"
#include "support/integrity.h"
#include "support/pg_test_db.h"

namespace verbd::storage {
namespace {

using testing::FaultVfs;
using testing::integrity_check;

class FaultTest : public ::testing::Test {
 protected:
  void SetUp() override {
    VERBD_SQLITE_ONLY("faults of the SQLite file's disk (the fault VFS) and of its writer's batches");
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
    auto list = store_->list_demonstrations("go", Page{500, 0}, {});
    ASSERT_TRUE(list.ok()) << list.error().message;
    EXPECT_EQ(list->items.size(), acked_.size());
    EXPECT_TRUE(store_->ping().ok());
  }

  // The verb's full training read in `store` is exactly `there` (ids and
  // lifted traces, in id order), and its change counter counted each once.
  static void expect_training_read(Store& store, const std::vector<std::pair<std::int64_t, NewDemonstration>>& there,
                                   const std::string& context) {
    auto verb = store.get_verb("go");
    ASSERT_TRUE(verb.ok());
    auto d = store.training_delta(verb->id, 0);
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->through, static_cast<std::int64_t>(there.size())) << context;
    ASSERT_EQ(d->changed.size(), there.size()) << context;
    for (std::size_t i = 0; i < there.size(); ++i) {
      EXPECT_EQ(d->changed[i].id, there[i].first) << context;
      EXPECT_TRUE(d->changed[i].lifted == lift(there[i].second.relational, there[i].second.binding)) << context;
    }
  }

  // Closes the store and checks the file on the default VFS: integrity,
  // every acknowledged demonstration, nothing else, and the training read.
  void expect_durable() {
    store_.reset();
    EXPECT_EQ(integrity_check(path_), "ok");

    auto s = SqliteStore::open({path_, 2000});
    ASSERT_TRUE(s.ok()) << s.error().message;
    auto list = (*s)->list_demonstrations("go", Page{500, 0}, {});
    ASSERT_TRUE(list.ok());
    ASSERT_EQ(list->items.size(), acked_.size());
    for (std::size_t i = 0; i < acked_.size(); ++i) {
      EXPECT_EQ(list->items[i].id, acked_[i].first);
      EXPECT_EQ(list->items[i].fluents,
                static_cast<std::int64_t>(acked_[i].second.relational.fluents.size()));
    }
    expect_training_read(**s, acked_, "after reopening");
  }

  // Group commit: runs `first` (a labelled upload), holds the writer thread
  // in its training listener (after its commit) until each of `writes` has
  // been handed to the writer from a thread of its own, then lets it go, so
  // that they all run in one batch. `while_held` runs while the writer is
  // held, before the writes start. Returns how many batches they took.
  std::uint64_t in_one_batch(const std::vector<std::function<void()>>& writes,
                             const std::function<void()>& while_held = nullptr) {
    std::mutex mu;
    std::condition_variable cv;
    bool holding = false, open = false, held_once = false;
    store_->set_training_listener([&](std::int64_t, std::int64_t) {
      std::unique_lock lock(mu);
      if (held_once) return;
      held_once = holding = true;
      cv.notify_all();
      cv.wait(lock, [&] { return open; });
    });
    std::thread first([&] { EXPECT_TRUE(add_locked(demo(4, 99)).ok()); });
    {
      std::unique_lock lock(mu);
      cv.wait(lock, [&] { return holding; });
    }
    const std::uint64_t before = store_->write_batches();
    if (while_held) while_held();
    std::vector<std::thread> threads;
    for (const auto& w : writes) threads.emplace_back(w);
    while (store_->queued_writes() < writes.size()) std::this_thread::yield();
    {
      std::lock_guard lock(mu);
      open = true;
    }
    cv.notify_all();
    first.join();
    for (auto& t : threads) t.join();
    store_->set_training_listener(nullptr);
    std::sort(acked_.begin(), acked_.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    return store_->write_batches() - before;
  }
  // add() from any thread.
  Result<Demonstration> add_locked(const NewDemonstration& d) {
    auto r = store_->add_demonstration("go", d, std::nullopt);
    std::lock_guard lock(acked_mu_);
    if (r.ok()) acked_.emplace_back(r->id, d);
    return r;
  }

  std::mutex acked_mu_;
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

// A crash right after a failed fsync: in a child process the store acknowledges
// one upload, the nth sync of the next upload's commit fails (the upload
// reports an error), and the child _exit()s with the store open: no
// checkpoint, no clean close, the WAL left as the crash left it. Reopened,
// the file is sound, every acknowledged upload is there, and the failed one
// is either absent or there whole, with the training read holding exactly
// the demonstrations that are there (SQLite may have written its WAL frames
// before the failed fsync; a later write would overwrite them, a crash
// keeps them). The reopened store takes writes.
TEST_F(FaultTest, ACrashRightAfterAFailedFsyncLosesNoAcknowledgedWrite) {
  store_.reset();
  // The syncs of one commit, counted on the first (acknowledged) upload.
  int syncs = 0;
  {
    auto s = SqliteStore::open({path_, 2000, FaultVfs::kName});
    ASSERT_TRUE(s.ok());
    vfs().reset();
    ASSERT_TRUE((*s)->add_demonstration("go", demo(4, 0), std::nullopt).ok());
    syncs = vfs().syncs();
    acked_.emplace_back(0, demo(4, 0));  // id filled from the listing below
  }
  ASSERT_GT(syncs, 0);
  {
    auto s = SqliteStore::open({path_, 2000});
    ASSERT_TRUE(s.ok());
    auto list = (*s)->list_demonstrations("go", Page{10, 0}, {});
    ASSERT_TRUE(list.ok() && list->items.size() == 1);
    acked_[0].first = list->items[0].id;
  }
  int kept_failed = 0;
  for (int n = 1; n <= syncs; ++n) {
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const NewDemonstration ok = demo(5, 10 * n), doomed = demo(7, 10 * n + 1);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::close(fds[0]);
      // {id of the acknowledged upload, id of the failed one or 0, faults}
      std::int64_t out[3] = {0, 0, 0};
      auto s = SqliteStore::open({path_, 2000, FaultVfs::kName});
      if (s.ok()) {
        auto* store = s->release();  // never destroyed: the crash closes nothing
        vfs().reset();
        if (auto a = store->add_demonstration("go", ok, std::nullopt); a.ok()) out[0] = a->id;
        vfs().fail_nth_sync(n);
        if (auto b = store->add_demonstration("go", doomed, std::nullopt); b.ok()) out[1] = b->id;
        out[2] = vfs().faults();
      }
      (void)!::write(fds[1], out, sizeof out);
      ::_exit(0);
    }
    ::close(fds[1]);
    std::int64_t got[3] = {0, 0, 0};
    ASSERT_EQ(::read(fds[0], got, sizeof got), static_cast<ssize_t>(sizeof got));
    ::close(fds[0]);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_GT(got[0], 0) << "sync " << n << ": the upload before the fault was not acknowledged";
    ASSERT_EQ(got[1], 0) << "sync " << n << ": the upload whose fsync failed was acknowledged";
    ASSERT_EQ(got[2], 1) << "sync " << n;
    acked_.emplace_back(got[0], ok);

    EXPECT_EQ(integrity_check(path_), "ok") << "sync " << n;
    auto s = SqliteStore::open({path_, 2000});
    ASSERT_TRUE(s.ok()) << s.error().message;
    auto list = (*s)->list_demonstrations("go", Page{500, 0}, {});
    ASSERT_TRUE(list.ok());
    std::size_t next = 0;
    for (const auto& d : list->items) {
      if (next < acked_.size() && d.id == acked_[next].first) {
        EXPECT_EQ(d.fluents, static_cast<std::int64_t>(acked_[next].second.relational.fluents.size()));
        ++next;
      } else {
        // Only the failed upload may be there besides them, whole.
        EXPECT_GT(d.id, got[0]) << "sync " << n << ": unexpected demonstration " << d.id;
        EXPECT_EQ(d.fluents, static_cast<std::int64_t>(doomed.relational.fluents.size()));
        acked_.emplace_back(d.id, doomed);  // from now on it is part of the store
        ++next;
        ++kept_failed;
      }
    }
    EXPECT_EQ(next, acked_.size()) << "sync " << n << ": an acknowledged demonstration is missing";
    expect_training_read(**s, acked_, "sync " + std::to_string(n) + ": the training read is not what is stored");
    auto more = (*s)->add_demonstration("go", demo(3, 100 + n), std::nullopt);
    ASSERT_TRUE(more.ok()) << more.error().message;
    acked_.emplace_back(more->id, demo(3, 100 + n));
  }
  std::cout << "[ crash after failed fsync ] " << syncs << " sync(s) per commit; the failed upload was kept "
            << kept_failed << " time(s)\n";
}

// Group commit: writes handed in while the writer is busy commit together,
// in one transaction (fewer fsyncs than writes), and each is durable.
TEST_F(FaultTest, ConcurrentWritesCommitInOneBatchAndAreAllDurable) {
  ASSERT_TRUE(add(demo(6, 0)).ok());
  const int syncs_before = vfs().syncs();
  ASSERT_TRUE(add(demo(6, 1)).ok());
  const int syncs_per_write = vfs().syncs() - syncs_before;
  ASSERT_GT(syncs_per_write, 0);
  constexpr int kWrites = 16;
  std::vector<Status> got(kWrites, Status::Ok());
  std::vector<std::function<void()>> writes;
  for (int i = 0; i < kWrites; ++i) {
    writes.emplace_back([&, i] {
      auto r = add_locked(demo(5, i));
      if (!r.ok()) got[i] = r.error();
    });
  }
  const int syncs_start = vfs().syncs();
  EXPECT_EQ(in_one_batch(writes), 1u);
  // The held upload's batch synced before syncs_start; the 16 share one commit.
  EXPECT_LT(vfs().syncs() - syncs_start, kWrites * syncs_per_write);
  for (const auto& s : got) EXPECT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(acked_.size(), 2u + 1u + kWrites);
  EXPECT_FALSE(store_->write_fault().has_value());
  expect_reads_served();
  expect_durable();
}

// A write that fails in a batch (a duplicate verb name) fails alone: the
// rest of its batch commits.
TEST_F(FaultTest, AFailingWriteInABatchFailsAloneAndTheOthersCommit) {
  ASSERT_TRUE(add(demo(6, 0)).ok());
  std::vector<Status> verbs(2, Status::Ok());
  std::vector<Status> uploads(6, Status::Ok());
  std::vector<std::function<void()>> writes;
  for (std::size_t i = 0; i < verbs.size(); ++i) {
    writes.emplace_back([&, i] {
      auto r = store_->create_verb("twice", {"agent"}, std::nullopt);
      if (!r.ok()) verbs[i] = r.error();
    });
  }
  for (std::size_t i = 0; i < uploads.size(); ++i) {
    writes.emplace_back([&, i] {
      auto r = add_locked(demo(4, static_cast<int>(i)));
      if (!r.ok()) uploads[i] = r.error();
    });
  }
  EXPECT_EQ(in_one_batch(writes), 1u);
  EXPECT_NE(verbs[0].ok(), verbs[1].ok()) << "exactly one of the two creates must fail";
  for (const auto& s : verbs) {
    if (!s.ok()) {
      EXPECT_EQ(s.error().code, ErrorCode::kConflict) << s.error().message;
    }
  }
  for (const auto& s : uploads) EXPECT_TRUE(s.ok()) << s.error().message;
  EXPECT_FALSE(store_->write_fault().has_value());
  expect_reads_served();
  expect_durable();
  auto s = SqliteStore::open({path_, 2000});
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE((*s)->get_verb("twice").ok());
}

// A batch whose COMMIT fails (its fsync) fails every write in it, none of
// them is visible, and the next batch commits.
TEST_F(FaultTest, AFailedCommitFailsEveryWriteOfItsBatchAndTheNextBatchSucceeds) {
  ASSERT_TRUE(add(demo(6, 0)).ok());
  std::vector<Status> uploads(6, Status::Ok());
  std::vector<std::function<void()>> writes;
  for (std::size_t i = 0; i < uploads.size(); ++i) {
    writes.emplace_back([&, i] {
      auto r = add_locked(demo(4, static_cast<int>(i)));
      uploads[i] = r.ok() ? Status::Ok() : Status(r.error());
    });
  }
  // Armed while the writer is held after the first upload's commit: the
  // next sync is the batch's COMMIT.
  EXPECT_EQ(in_one_batch(writes, [] { vfs().fail_nth_sync(1); }), 1u);
  EXPECT_EQ(vfs().faults(), 1);
  for (const auto& s : uploads) {
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().code, ErrorCode::kInternal) << s.error().message;
  }
  ASSERT_TRUE(store_->write_fault().has_value());
  expect_reads_served();  // none of the batch is visible
  ASSERT_TRUE(add(demo(6, 2)).ok());
  EXPECT_FALSE(store_->write_fault().has_value());
  expect_durable();
}

}  // namespace
}  // namespace verbd::storage
