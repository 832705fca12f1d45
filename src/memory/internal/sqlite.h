// Thin RAII over the SQLite C API for the store: a connection and prepared statements with
// typed binding and reading. Only src/memory includes sqlite3.h.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "common/output_folder.h"  // BusyError

namespace hitf::memory::internal {

/// A SQLite failure with the database's message and code.
class SqliteError : public std::runtime_error {
 public:
  SqliteError(const std::string& what, int code) : std::runtime_error(what), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

/// Throws the error for a failed SQLite call: BusyError when another process holds the database
/// past the busy timeout (SQLITE_BUSY, SQLITE_LOCKED: a concurrency conflict, not bad input),
/// SqliteError otherwise.
[[noreturn]] inline void ThrowSqliteError(const std::string& what, int code) {
  const int primary = code & 0xff;
  if (primary == SQLITE_BUSY || primary == SQLITE_LOCKED) {
    throw BusyError(what + " (another process is writing the database; try again when it is done)");
  }
  throw SqliteError(what, code);
}

/// A prepared statement; reset (and its bindings cleared) before each use by the store.
class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql) : db_(db) {
    if (sqlite3_prepare_v3(db, sql.data(), int(sql.size()), SQLITE_PREPARE_PERSISTENT, &stmt_, nullptr) != SQLITE_OK) {
      ThrowSqliteError(std::string(sqlite3_errmsg(db)) + " in: " + std::string(sql), sqlite3_errcode(db));
    }
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& Reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
    return *this;
  }
  Statement& Bind(int i, std::string_view v) {
    Check(sqlite3_bind_text(stmt_, i, v.data(), int(v.size()), SQLITE_TRANSIENT));
    return *this;
  }
  Statement& Bind(int i, int64_t v) {
    Check(sqlite3_bind_int64(stmt_, i, v));
    return *this;
  }
  Statement& Bind(int i, double v) {
    Check(sqlite3_bind_double(stmt_, i, v));
    return *this;
  }
  Statement& BindNull(int i) {
    Check(sqlite3_bind_null(stmt_, i));
    return *this;
  }
  Statement& BindBlob(int i, const void* data, size_t bytes) {
    Check(sqlite3_bind_blob64(stmt_, i, data, bytes, SQLITE_TRANSIENT));
    return *this;
  }
  /// Steps once: true when a row is available, false when done; throws on error.
  bool Step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    ThrowSqliteError(sqlite3_errmsg(db_), sqlite3_extended_errcode(db_));
  }
  /// Steps to completion (for statements without rows).
  void Run() {
    while (Step()) {
    }
  }
  int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }
  double Real(int col) const { return sqlite3_column_double(stmt_, col); }
  bool IsNull(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
  std::string Text(int col) const {
    const auto* p = sqlite3_column_text(stmt_, col);
    return p ? std::string(reinterpret_cast<const char*>(p), size_t(sqlite3_column_bytes(stmt_, col))) : std::string();
  }
  std::vector<unsigned char> Blob(int col) const {
    const auto* p = static_cast<const unsigned char*>(sqlite3_column_blob(stmt_, col));
    return p ? std::vector<unsigned char>(p, p + sqlite3_column_bytes(stmt_, col)) : std::vector<unsigned char>();
  }

 private:
  void Check(int rc) {
    if (rc != SQLITE_OK) ThrowSqliteError(sqlite3_errmsg(db_), rc);
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

/// An open connection; closed on destruction.
class Connection {
 public:
  Connection() = default;
  ~Connection() {
    if (db_) sqlite3_close_v2(db_);
  }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  /// Opens `path` with sqlite3_open_v2 flags; throws SqliteError.
  void Open(const std::string& path, int flags) {
    const int rc = sqlite3_open_v2(path.c_str(), &db_, flags | SQLITE_OPEN_NOMUTEX, nullptr);
    if (rc != SQLITE_OK) {
      const std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
      ThrowSqliteError(msg, rc);
    }
    sqlite3_extended_result_codes(db_, 1);
  }
  /// Runs SQL without results (may hold several statements).
  void Exec(const std::string& sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      std::string msg = err ? err : sqlite3_errmsg(db_);
      sqlite3_free(err);
      ThrowSqliteError(msg, sqlite3_extended_errcode(db_));
    }
  }
  sqlite3* get() const { return db_; }

 private:
  sqlite3* db_ = nullptr;
};

}  // namespace hitf::memory::internal
