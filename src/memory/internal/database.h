// An opened, checked and migrated SQLite database with a prepared-statement cache: what the Store
// and the ResponseCache share. Only src/memory includes this.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "memory/internal/sqlite.h"

namespace hitf::memory::internal {

/// A cached statement in use; reset when it goes out of scope, so that no statement is left
/// mid-way and the connection's read snapshot is released after every call.
class ScopedStatement {
 public:
  explicit ScopedStatement(Statement& s) : s_(s) {}
  ~ScopedStatement() { s_.Reset(); }
  ScopedStatement(const ScopedStatement&) = delete;
  ScopedStatement& operator=(const ScopedStatement&) = delete;
  Statement* operator->() { return &s_; }
  Statement& operator*() { return s_; }

 private:
  Statement& s_;
};

/// BEGIN IMMEDIATE ... COMMIT, rolled back if not committed.
class Transaction {
 public:
  Transaction(Statement& begin, Statement& commit, Statement& rollback);
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();
  void Commit();

 private:
  Statement& commit_;
  Statement& rollback_;
  bool done_ = false;
};

/// How to open a database file of one kind.
struct OpenSpec {
  std::filesystem::path path;
  bool read_only = false, create = true, verify = true;
  std::vector<const char*> migrations;  // migrations[i] takes schema version i to i + 1
  std::string kind;                     // "HITF store", for messages
  std::string init_hint;                // how to create one, for messages
  int32_t application_id = 0;           // PRAGMA application_id that marks files of this kind
};

/// The connection and its statements. Open() throws InputError naming the file for a missing,
/// non-database, corrupt, foreign or newer-schema file (leaving it unchanged), and migrates an
/// older schema forward in one transaction when writable.
class Database {
 public:
  void Open(const OpenSpec& spec);
  /// A cached prepared statement, reset for use and reset again when the handle goes.
  ScopedStatement Sql(std::string_view sql) { return ScopedStatement(Prepared(sql)); }
  Transaction Begin() { return Transaction(Prepared("BEGIN IMMEDIATE"), Prepared("COMMIT"), Prepared("ROLLBACK")); }
  /// The first column of the first row, as text.
  std::optional<std::string> Scalar(std::string_view sql);
  void Exec(const std::string& sql) { db_.Exec(sql); }
  sqlite3* handle() const { return db_.get(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  /// Reads the header in one snapshot: the schema version (returned), and InputError for a corrupt,
  /// foreign or newer-schema file.
  int64_t CheckHeader(const OpenSpec& spec);
  /// Takes the schema from `version` to the latest in one transaction (InputError when read-only).
  void Migrate(const OpenSpec& spec, int64_t version);
  Statement& Prepared(std::string_view sql);
  std::filesystem::path path_;
  Connection db_;
  std::map<std::string, std::unique_ptr<Statement>, std::less<>> statements_;
};

}  // namespace hitf::memory::internal
