#include "support/fault_vfs.h"

#include <sqlite3.h>

#include <cstdio>
#include <cstdlib>
#include <thread>

namespace verbd::testing {
namespace {

sqlite3_vfs* g_real = nullptr;  // the default VFS everything is forwarded to

// Our file: the real file's state lives right behind it (szOsFile covers both).
struct FaultFile {
  sqlite3_file base;
  sqlite3_file* real;
};

sqlite3_file* real_of(sqlite3_file* f) {
  return reinterpret_cast<FaultFile*>(f)->real;
}
const sqlite3_io_methods* m(sqlite3_file* f) {
  return real_of(f)->pMethods;
}

int x_close(sqlite3_file* f) {
  return m(f)->xClose(real_of(f));
}
int x_read(sqlite3_file* f, void* p, int n, sqlite3_int64 off) {
  return m(f)->xRead(real_of(f), p, n, off);
}
int x_write(sqlite3_file* f, const void* p, int n, sqlite3_int64 off) {
  sqlite3_int64 size = 0;
  if (m(f)->xFileSize(real_of(f), &size) != SQLITE_OK) size = 0;
  if (int rc = FaultVfs::instance().on_write(off + n, size); rc != 0) return rc;
  return m(f)->xWrite(real_of(f), p, n, off);
}
int x_truncate(sqlite3_file* f, sqlite3_int64 size) {
  return m(f)->xTruncate(real_of(f), size);
}
int x_sync(sqlite3_file* f, int flags) {
  if (int rc = FaultVfs::instance().on_sync(); rc != 0) return rc;
  return m(f)->xSync(real_of(f), flags);
}
int x_file_size(sqlite3_file* f, sqlite3_int64* size) {
  return m(f)->xFileSize(real_of(f), size);
}
int x_lock(sqlite3_file* f, int l) {
  return m(f)->xLock(real_of(f), l);
}
int x_unlock(sqlite3_file* f, int l) {
  return m(f)->xUnlock(real_of(f), l);
}
int x_check_reserved(sqlite3_file* f, int* out) {
  return m(f)->xCheckReservedLock(real_of(f), out);
}
int x_file_control(sqlite3_file* f, int op, void* arg) {
  return m(f)->xFileControl(real_of(f), op, arg);
}
int x_sector_size(sqlite3_file* f) {
  return m(f)->xSectorSize(real_of(f));
}
int x_device(sqlite3_file* f) {
  return m(f)->xDeviceCharacteristics(real_of(f));
}
int x_shm_map(sqlite3_file* f, int pg, int sz, int extend, void volatile** pp) {
  return m(f)->xShmMap(real_of(f), pg, sz, extend, pp);
}
int x_shm_lock(sqlite3_file* f, int off, int n, int flags) {
  return m(f)->xShmLock(real_of(f), off, n, flags);
}
void x_shm_barrier(sqlite3_file* f) {
  m(f)->xShmBarrier(real_of(f));
}
int x_shm_unmap(sqlite3_file* f, int del) {
  return m(f)->xShmUnmap(real_of(f), del);
}
int x_fetch(sqlite3_file* f, sqlite3_int64 off, int n, void** pp) {
  return m(f)->xFetch(real_of(f), off, n, pp);
}
int x_unfetch(sqlite3_file* f, sqlite3_int64 off, void* p) {
  return m(f)->xUnfetch(real_of(f), off, p);
}

// Version 1 for files whose real methods are version 1 (no shared memory),
// version 3 for the others, so SQLite asks ours only for what theirs has.
const sqlite3_io_methods kMethodsV3 = {3,           x_close,          x_read,         x_write,
                                       x_truncate,  x_sync,           x_file_size,    x_lock,
                                       x_unlock,    x_check_reserved, x_file_control, x_sector_size,
                                       x_device,    x_shm_map,        x_shm_lock,     x_shm_barrier,
                                       x_shm_unmap, x_fetch,          x_unfetch};
const sqlite3_io_methods kMethodsV1 = {
    1,       x_close,  x_read,           x_write,        x_truncate,    x_sync,   x_file_size,
    x_lock,  x_unlock, x_check_reserved, x_file_control, x_sector_size, x_device, nullptr,
    nullptr, nullptr,  nullptr,          nullptr,        nullptr};

int v_open(sqlite3_vfs*, sqlite3_filename name, sqlite3_file* f, int flags, int* out_flags) {
  auto* ff = reinterpret_cast<FaultFile*>(f);
  ff->real = reinterpret_cast<sqlite3_file*>(ff + 1);
  ff->real->pMethods = nullptr;
  const int rc = g_real->xOpen(g_real, name, ff->real, flags, out_flags);
  // SQLite calls xClose when pMethods is set, even after a failed open.
  const auto* rm = ff->real->pMethods;
  ff->base.pMethods = rm == nullptr ? nullptr : rm->iVersion >= 3 ? &kMethodsV3 : &kMethodsV1;
  return rc;
}
int v_delete(sqlite3_vfs*, const char* name, int sync) {
  return g_real->xDelete(g_real, name, sync);
}
int v_access(sqlite3_vfs*, const char* name, int flags, int* out) {
  return g_real->xAccess(g_real, name, flags, out);
}
int v_full_pathname(sqlite3_vfs*, const char* name, int n, char* out) {
  return g_real->xFullPathname(g_real, name, n, out);
}
void* v_dl_open(sqlite3_vfs*, const char* name) {
  return g_real->xDlOpen(g_real, name);
}
void v_dl_error(sqlite3_vfs*, int n, char* msg) {
  g_real->xDlError(g_real, n, msg);
}
void (*v_dl_sym(sqlite3_vfs*, void* h, const char* sym))(void) {
  return g_real->xDlSym(g_real, h, sym);
}
void v_dl_close(sqlite3_vfs*, void* h) {
  g_real->xDlClose(g_real, h);
}
int v_randomness(sqlite3_vfs*, int n, char* out) {
  return g_real->xRandomness(g_real, n, out);
}
int v_sleep(sqlite3_vfs*, int us) {
  return g_real->xSleep(g_real, us);
}
int v_current_time(sqlite3_vfs*, double* t) {
  return g_real->xCurrentTime(g_real, t);
}
int v_last_error(sqlite3_vfs*, int n, char* msg) {
  return g_real->xGetLastError(g_real, n, msg);
}
int v_current_time64(sqlite3_vfs*, sqlite3_int64* t) {
  return g_real->xCurrentTimeInt64(g_real, t);
}

sqlite3_vfs g_vfs;

}  // namespace

FaultVfs& FaultVfs::instance() {
  static FaultVfs* vfs = [] {
    g_real = sqlite3_vfs_find(nullptr);
    if (g_real == nullptr || g_real->iVersion < 2) {
      std::fprintf(stderr, "fault_vfs: no default SQLite VFS of version 2 or later\n");
      std::abort();
    }
    g_vfs = sqlite3_vfs{};
    g_vfs.iVersion = 2;
    g_vfs.szOsFile = static_cast<int>(sizeof(FaultFile)) + g_real->szOsFile;
    g_vfs.mxPathname = g_real->mxPathname;
    g_vfs.zName = kName;
    g_vfs.xOpen = v_open;
    g_vfs.xDelete = v_delete;
    g_vfs.xAccess = v_access;
    g_vfs.xFullPathname = v_full_pathname;
    g_vfs.xDlOpen = v_dl_open;
    g_vfs.xDlError = v_dl_error;
    g_vfs.xDlSym = v_dl_sym;
    g_vfs.xDlClose = v_dl_close;
    g_vfs.xRandomness = v_randomness;
    g_vfs.xSleep = v_sleep;
    g_vfs.xCurrentTime = v_current_time;
    g_vfs.xGetLastError = v_last_error;
    g_vfs.xCurrentTimeInt64 = v_current_time64;
    if (sqlite3_vfs_register(&g_vfs, 0) != SQLITE_OK) {
      std::fprintf(stderr, "fault_vfs: sqlite3_vfs_register failed\n");
      std::abort();
    }
    return new FaultVfs();
  }();
  return *vfs;
}

void FaultVfs::fail_nth_write(int nth) {
  std::lock_guard lock(mu_);
  write_countdown_ = nth;
}
void FaultVfs::fail_nth_sync(int nth) {
  std::lock_guard lock(mu_);
  sync_countdown_ = nth;
}
void FaultVfs::fail_all_writes(bool on) {
  std::lock_guard lock(mu_);
  all_writes_ = on;
}
void FaultVfs::fail_all_syncs(bool on) {
  std::lock_guard lock(mu_);
  all_syncs_ = on;
}
void FaultVfs::set_disk_full(bool full) {
  std::lock_guard lock(mu_);
  full_ = full;
}
void FaultVfs::reset() {
  std::lock_guard lock(mu_);
  write_countdown_ = sync_countdown_ = 0;
  all_writes_ = all_syncs_ = full_ = false;
  sync_delay_ = std::chrono::milliseconds(0);
  writes_ = syncs_ = faults_ = 0;
}
void FaultVfs::set_sync_delay(std::chrono::milliseconds delay) {
  std::lock_guard lock(mu_);
  sync_delay_ = delay;
}
int FaultVfs::writes() const {
  std::lock_guard lock(mu_);
  return writes_;
}
int FaultVfs::syncs() const {
  std::lock_guard lock(mu_);
  return syncs_;
}
int FaultVfs::faults() const {
  std::lock_guard lock(mu_);
  return faults_;
}

int FaultVfs::on_write(long long end, long long size) {
  std::lock_guard lock(mu_);
  ++writes_;
  int rc = 0;
  if (write_countdown_ > 0 && --write_countdown_ == 0) rc = SQLITE_IOERR_WRITE;
  if (all_writes_) rc = SQLITE_IOERR_WRITE;
  if (rc == 0 && full_ && end > size) rc = SQLITE_FULL;
  if (rc != 0) ++faults_;
  return rc;
}

int FaultVfs::on_sync() {
  std::unique_lock lock(mu_);
  if (sync_delay_.count() > 0) {
    const auto delay = sync_delay_;
    lock.unlock();  // the controls stay usable while a sync is slow
    std::this_thread::sleep_for(delay);
    lock.lock();
  }
  ++syncs_;
  int rc = 0;
  if (sync_countdown_ > 0 && --sync_countdown_ == 0) rc = SQLITE_IOERR_FSYNC;
  if (all_syncs_) rc = SQLITE_IOERR_FSYNC;
  if (rc != 0) ++faults_;
  return rc;
}

}  // namespace verbd::testing
