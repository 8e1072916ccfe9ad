#include "store/connection_pool.h"

namespace scalestudy::store {

StatusOr<std::unique_ptr<ConnectionPool>> ConnectionPool::Open(const std::string& target,
                                                               int size) {
  std::unique_ptr<ConnectionPool> pool(new ConnectionPool());
  for (int i = 0; i < std::max(1, size); ++i) {
    auto db = Database::Open(target, DatabaseOptions{.create = false, .writers = &pool->writers_});
    if (!db.ok()) return db.status();
    pool->dialect_ = (*db)->dialect();
    pool->idle_.push_back(std::move(db).value());
  }
  return pool;
}

ConnectionPool::Lease ConnectionPool::Acquire() {
  std::unique_ptr<Database> db;
  {
    std::unique_lock lock(mutex_);
    available_.wait(lock, [&] { return !idle_.empty(); });
    db = std::move(idle_.back());
    idle_.pop_back();
  }
  // Outside the pool's lock: a reconnect may wait for the server's connect timeout. One that fails
  // leaves the connection broken: its first statement answers Unavailable, and the next lease
  // tries again.
  if (db->Broken()) db->Reconnect().IgnoreError();
  return Lease(*this, std::move(db));
}

void ConnectionPool::Return(std::unique_ptr<Database> db) {
  {
    std::lock_guard lock(mutex_);
    idle_.push_back(std::move(db));
  }
  available_.notify_one();
}

}  // namespace scalestudy::store
