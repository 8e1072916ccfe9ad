// A SQLite VFS for tests that wraps the default one: it counts xSync calls on write-ahead logs
// ("-wal" files), to prove that a commit reached the disk before the server acknowledged it, and
// can make every write fail as on a full disk. Constructing it makes it the default VFS for
// connections opened afterwards; the destructor restores the previous default. One at a time
// per process.
#ifndef TESTS_SERVER_TEST_VFS_H_
#define TESTS_SERVER_TEST_VFS_H_

#include <sqlite3.h>

#include <atomic>
#include <cstdlib>

namespace scalestudy::testing {

class TestVfs {
 public:
  TestVfs() {
    base_ = sqlite3_vfs_find(nullptr);
    vfs_ = *base_;
    vfs_.zName = "scalestudy_test_vfs";
    vfs_.szOsFile = static_cast<int>(sizeof(File)) + base_->szOsFile;
    vfs_.pAppData = nullptr;
    vfs_.pNext = nullptr;
    vfs_.xOpen = &Open;
    instance_ = this;
    if (sqlite3_vfs_register(&vfs_, /*makeDflt=*/1) != SQLITE_OK) std::abort();
  }
  ~TestVfs() {
    sqlite3_vfs_unregister(&vfs_);
    sqlite3_vfs_register(base_, /*makeDflt=*/1);
    instance_ = nullptr;
  }
  TestVfs(const TestVfs&) = delete;
  TestVfs& operator=(const TestVfs&) = delete;

  // xSync calls on "-wal" files so far.
  int wal_syncs() const { return wal_syncs_.load(); }
  // While true, every write fails with SQLITE_FULL ("database or disk is full").
  void FailWrites(bool fail) { fail_writes_ = fail; }

 private:
  // Our file object: the methods table, whether it is a WAL, and the real file right after it.
  struct File {
    sqlite3_file base;
    bool wal;
    sqlite3_file* Real() { return reinterpret_cast<sqlite3_file*>(this + 1); }
  };
  static sqlite3_file* Real(sqlite3_file* f) { return reinterpret_cast<File*>(f)->Real(); }
  static const sqlite3_io_methods* M(sqlite3_file* f) { return Real(f)->pMethods; }

  static int Open(sqlite3_vfs*, const char* name, sqlite3_file* f, int flags, int* out) {
    File* file = reinterpret_cast<File*>(f);
    file->wal = (flags & SQLITE_OPEN_WAL) != 0;
    const int code = instance_->base_->xOpen(instance_->base_, name, file->Real(), flags, out);
    file->base.pMethods = file->Real()->pMethods != nullptr ? &kMethods : nullptr;
    return code;
  }
  static int Close(sqlite3_file* f) { return M(f)->xClose(Real(f)); }
  static int Read(sqlite3_file* f, void* p, int n, sqlite3_int64 at) {
    return M(f)->xRead(Real(f), p, n, at);
  }
  static int Write(sqlite3_file* f, const void* p, int n, sqlite3_int64 at) {
    if (instance_->fail_writes_) return SQLITE_FULL;
    return M(f)->xWrite(Real(f), p, n, at);
  }
  static int Truncate(sqlite3_file* f, sqlite3_int64 size) {
    return M(f)->xTruncate(Real(f), size);
  }
  static int Sync(sqlite3_file* f, int flags) {
    if (reinterpret_cast<File*>(f)->wal) ++instance_->wal_syncs_;
    return M(f)->xSync(Real(f), flags);
  }
  static int FileSize(sqlite3_file* f, sqlite3_int64* size) {
    return M(f)->xFileSize(Real(f), size);
  }
  static int Lock(sqlite3_file* f, int level) { return M(f)->xLock(Real(f), level); }
  static int Unlock(sqlite3_file* f, int level) { return M(f)->xUnlock(Real(f), level); }
  static int CheckReservedLock(sqlite3_file* f, int* out) {
    return M(f)->xCheckReservedLock(Real(f), out);
  }
  static int FileControl(sqlite3_file* f, int op, void* arg) {
    return M(f)->xFileControl(Real(f), op, arg);
  }
  static int SectorSize(sqlite3_file* f) { return M(f)->xSectorSize(Real(f)); }
  static int DeviceCharacteristics(sqlite3_file* f) {
    return M(f)->xDeviceCharacteristics(Real(f));
  }
  static int ShmMap(sqlite3_file* f, int region, int size, int extend, void volatile** out) {
    return M(f)->xShmMap(Real(f), region, size, extend, out);
  }
  static int ShmLock(sqlite3_file* f, int offset, int n, int flags) {
    return M(f)->xShmLock(Real(f), offset, n, flags);
  }
  static void ShmBarrier(sqlite3_file* f) { M(f)->xShmBarrier(Real(f)); }
  static int ShmUnmap(sqlite3_file* f, int remove) { return M(f)->xShmUnmap(Real(f), remove); }
  static int Fetch(sqlite3_file* f, sqlite3_int64 at, int n, void** out) {
    return M(f)->xFetch(Real(f), at, n, out);
  }
  static int Unfetch(sqlite3_file* f, sqlite3_int64 at, void* p) {
    return M(f)->xUnfetch(Real(f), at, p);
  }

  // Version 3, as the unix VFS's files: WAL needs the shared-memory methods.
  static constexpr sqlite3_io_methods kMethods = {3,
                                                  &Close,
                                                  &Read,
                                                  &Write,
                                                  &Truncate,
                                                  &Sync,
                                                  &FileSize,
                                                  &Lock,
                                                  &Unlock,
                                                  &CheckReservedLock,
                                                  &FileControl,
                                                  &SectorSize,
                                                  &DeviceCharacteristics,
                                                  &ShmMap,
                                                  &ShmLock,
                                                  &ShmBarrier,
                                                  &ShmUnmap,
                                                  &Fetch,
                                                  &Unfetch};

  static inline TestVfs* instance_ = nullptr;
  sqlite3_vfs* base_ = nullptr;
  sqlite3_vfs vfs_{};
  std::atomic<int> wal_syncs_{0};
  std::atomic<bool> fail_writes_{false};
};

}  // namespace scalestudy::testing

#endif  // TESTS_SERVER_TEST_VFS_H_
