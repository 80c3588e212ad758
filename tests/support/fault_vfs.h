// FaultVfs: a SQLite VFS for tests that forwards everything to the default
// VFS and, when told to, makes writes or fsyncs fail the way a sick disk
// does: one chosen write or sync (the Nth from now), every one from now on,
// or a full disk (SQLITE_FULL on any write that would grow a file) until
// space returns; or makes every fsync slow. A store opened with
// SqliteOptions::vfs = FaultVfs::kName runs on it; nothing in production
// code knows it exists.
//
// Ownership and threading: one process-wide instance, registered with
// SQLite (not as the default VFS) on the first call to instance() and never
// unregistered. Its controls may be called from any thread while SQLite
// uses the VFS from others; every file of every connection opened on it
// (main file, WAL, journals, temporary files) shares the same faults.
// Errors: the injected ones only (SQLITE_IOERR_WRITE, SQLITE_IOERR_FSYNC,
// SQLITE_FULL); instance() aborts the test process if registration fails.
#pragma once

#include <chrono>
#include <mutex>

namespace verbd::testing {

class FaultVfs {
 public:
  static constexpr const char* kName = "verbd-fault";

  // Registers the VFS on first use.
  static FaultVfs& instance();

  // The nth write (or sync) from now (1: the next one) fails once with an
  // I/O error; 0 cancels.
  void fail_nth_write(int nth);
  void fail_nth_sync(int nth);
  // Every write (or sync) fails with an I/O error while on.
  void fail_all_writes(bool on);
  void fail_all_syncs(bool on);
  // While full, a write that would make a file larger fails with
  // SQLITE_FULL; writes inside a file's current size still succeed, as on
  // a real full disk.
  void set_disk_full(bool full);
  // Every sync takes `delay` longer (0: as the disk does), as on a slow or
  // busy disk: a write's COMMIT lasts at least that long.
  void set_sync_delay(std::chrono::milliseconds delay);
  // No faults, counters at zero.
  void reset();

  // Since the last reset: writes and syncs seen, and faults injected.
  int writes() const;
  int syncs() const;
  int faults() const;

  // Used by the VFS callbacks (fault_vfs.cpp): the SQLite result a write of
  // `end` bytes into a file now `size` bytes long should get instead of
  // being done, or 0 to do it; likewise for a sync.
  int on_write(long long end, long long size);
  int on_sync();

 private:
  FaultVfs() = default;

  mutable std::mutex mu_;
  int write_countdown_ = 0;
  int sync_countdown_ = 0;
  bool all_writes_ = false;
  bool all_syncs_ = false;
  bool full_ = false;
  std::chrono::milliseconds sync_delay_{0};
  int writes_ = 0;
  int syncs_ = 0;
  int faults_ = 0;
};

}  // namespace verbd::testing
