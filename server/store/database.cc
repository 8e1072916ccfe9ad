#include "store/database.h"

#include "store/postgres_database.h"
#include "store/sqlite_database.h"

namespace scalestudy::store {

Statement& Statement::operator=(Statement&& other) noexcept {
  if (this != &other) {
    Release();
    impl_ = other.impl_;
    other.impl_ = nullptr;
  }
  return *this;
}

Statement::~Statement() { Release(); }

void Statement::Release() {
  if (impl_ == nullptr) return;
  impl_->Reset();
  impl_->in_use = false;
  impl_ = nullptr;
}

Status Statement::Run() {
  auto row = Step();
  if (!row.ok()) return row.status();
  if (*row) return Status::Error("statement returned a row: '" + impl_->sql() + "'");
  return Status::Ok();
}

bool IsPostgresTarget(std::string_view target) {
  return target.starts_with("postgresql://") || target.starts_with("postgres://");
}

StatusOr<std::unique_ptr<Database>> Database::Open(const std::string& target,
                                                   DatabaseOptions options) {
  if (IsPostgresTarget(target)) {
    auto db = PostgresDatabase::Open(target, options);
    if (!db.ok()) return db.status();
    return std::unique_ptr<Database>(std::move(db).value());
  }
  auto db = SqliteDatabase::Open(target, options);
  if (!db.ok()) return db.status();
  return std::unique_ptr<Database>(std::move(db).value());
}

StatusOr<Statement> Database::Prepare(std::string_view sql) {
  std::vector<std::unique_ptr<PreparedStatement>>& copies = cache_[std::string(sql)];
  for (const auto& copy : copies) {
    if (copy->in_use) continue;
    copy->in_use = true;
    return Statement(copy.get());
  }
  auto prepared = PrepareNew(sql);
  if (!prepared.ok()) return prepared.status();
  copies.push_back(std::move(prepared).value());
  copies.back()->in_use = true;
  return Statement(copies.back().get());
}

StatusOr<std::unique_ptr<Transaction>> Transaction::Begin(Database& db) {
  if (Status s = db.Begin(); !s.ok()) return s;
  return std::unique_ptr<Transaction>(new Transaction(db));
}

Transaction::~Transaction() {
  if (!done_) db_.Rollback();
}

Status Transaction::Commit() {
  done_ = true;
  return db_.Commit();
}

}  // namespace scalestudy::store
