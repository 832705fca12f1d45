#include "memory/internal/database.h"

#include "common/common.h"

namespace hitf::memory::internal {
namespace {

// "file:" URI of a path, escaping what SQLite's URI parser would read as syntax
std::string SqliteUri(const std::filesystem::path& path, const std::string& query) {
  std::string uri = "file://";  // an empty authority, then the absolute path ("//x" stays a path)
  for (char c : std::filesystem::absolute(path).string()) {
    if (c == '%' || c == '?' || c == '#') {
      static const char* hex = "0123456789ABCDEF";
      uri += '%';
      uri += hex[(static_cast<unsigned char>(c) >> 4) & 0xF];
      uri += hex[static_cast<unsigned char>(c) & 0xF];
    } else {
      uri += c;
    }
  }
  return uri + "?" + query;
}

// throws the InputError naming the database file
[[noreturn]] void Fail(const OpenSpec& spec, const std::string& field, const std::string& reason) {
  throw InputError(spec.path.string(), field, reason);
}

// read-only media (or a folder this user cannot write): a WAL database needs its -shm file,
// which cannot be made here. With no -wal, -shm or -journal beside it, no writer is at work
// and nothing is unmerged, so the file is opened immutable (no locks, no -shm). An existing
// -shm lets SQLite read read-only as usual; a -wal without one, or a hot -journal, cannot be
// read safely from here.
void OpenOnReadOnlyMedia(const OpenSpec& spec, std::string* target, int* flags) {
  std::error_code ec;
  const auto beside = [&](const char* suffix) {
    std::filesystem::path p = spec.path;
    p += suffix;
    return p;
  };
  const auto non_empty = [&](const std::filesystem::path& p) {
    return std::filesystem::exists(p, ec) && std::filesystem::file_size(p, ec) > 0;
  };
  if (non_empty(beside("-journal"))) {
    Fail(spec, "", "the folder is read-only and a -journal file beside the database holds an unfinished write; "
                   "copy the database with its -journal file to a writable folder to read it");
  } else if (!std::filesystem::exists(beside("-shm"), ec)) {
    // an active WAL writer always has a -shm: without one, an empty -wal is a leftover
    if (non_empty(beside("-wal"))) {
      Fail(spec, "", "the folder is read-only and the database's -wal file holds changes not yet merged into it; "
                     "copy the database with its -wal file to a writable folder to read it");
    }
    *target = SqliteUri(spec.path, "immutable=1");
    *flags |= SQLITE_OPEN_URI;
  }
}

}  // namespace

Transaction::Transaction(Statement& begin, Statement& commit, Statement& rollback) : commit_(commit), rollback_(rollback) {
  begin.Reset().Run();
}

Transaction::~Transaction() {
  if (!done_) {
    try {
      rollback_.Reset().Run();
    } catch (const std::exception&) {  // a destructor does not throw (a busy database included)
    }
  }
}

void Transaction::Commit() {
  commit_.Reset().Run();
  done_ = true;
}

Statement& Database::Prepared(std::string_view sql) {
  auto it = statements_.find(sql);
  if (it == statements_.end()) it = statements_.emplace(std::string(sql), std::make_unique<Statement>(db_.get(), sql)).first;
  return it->second->Reset();
}

std::optional<std::string> Database::Scalar(std::string_view sql) {
  auto q = Sql(sql);
  return q->Step() ? std::optional<std::string>(q->Text(0)) : std::nullopt;
}

void Database::Open(const OpenSpec& spec) {
  path_ = spec.path;
  const std::string where = spec.path.string();
  auto fail = [&](const std::string& field, const std::string& reason) { throw InputError(where, field, reason); };
  std::error_code ec;
  const bool exists = std::filesystem::exists(spec.path, ec);
  if (exists && std::filesystem::is_directory(spec.path, ec)) fail("", "is a directory, not a database");
  if (!exists && (spec.read_only || !spec.create)) fail("", "no such database (" + spec.init_hint + ")");
  const int schema_version = int(spec.migrations.size());
  std::string target = where;
  int flags = spec.read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | (spec.create ? SQLITE_OPEN_CREATE : 0));
  if (spec.read_only && !FolderOfFileWritable(spec.path)) OpenOnReadOnlyMedia(spec, &target, &flags);
  try {
    db_.Open(target, flags);
    sqlite3_busy_timeout(db_.get(), 5000);
    const int64_t version = CheckHeader(spec);
    db_.Exec("PRAGMA foreign_keys = ON");
    db_.Exec("PRAGMA cache_size = -16384");  // 16 MiB page cache: a 100 k-item store stays in memory
    db_.Exec("PRAGMA temp_store = MEMORY");  // GROUP BY sorts in memory
    db_.Exec("PRAGMA mmap_size = 268435456");
    if (!spec.read_only) {
      db_.Exec("PRAGMA journal_mode = WAL");
      db_.Exec("PRAGMA synchronous = NORMAL");
      db_.Exec("PRAGMA wal_autocheckpoint = 8000");  // fewer, larger checkpoints (32 MiB of WAL)
    }
    if (version < schema_version) Migrate(spec, version);
  } catch (const SqliteError& e) {
    fail("", std::string("cannot use the database: ") + e.what());
  }
}

int64_t Database::CheckHeader(const OpenSpec& spec) {
  const int schema_version = int(spec.migrations.size());
  // the header checks read one snapshot: another process creating the same file meanwhile
  // cannot make it look half made (version 0 read before its commit, its tables after)
  db_.Exec("BEGIN");
  // the first read of the header: "file is not a database" shows up here
  const int64_t version = std::stoll(Scalar("PRAGMA user_version").value_or("0"));
  if (spec.verify) {
    const std::string check = Scalar("PRAGMA quick_check").value_or("ok");
    if (check != "ok") Fail(spec, "", "database is corrupt: " + check);
  }
  if (version > schema_version) {
    Fail(spec, "user_version", "schema version " + std::to_string(version) + " is newer than this build knows (" +
                                   std::to_string(schema_version) + "); use a newer hitf");
  }
  if (version == 0 && Scalar("SELECT count(*) FROM sqlite_master WHERE type = 'table'").value_or("0") != "0") {
    Fail(spec, "", "an SQLite database, but not a " + spec.kind + " (user_version 0 and other tables)");
  }
  if (version > 0 && std::stoll(Scalar("PRAGMA application_id").value_or("0")) != spec.application_id) {
    Fail(spec, "application_id", "an SQLite database, but not a " + spec.kind);
  }
  db_.Exec("COMMIT");
  return version;
}

void Database::Migrate(const OpenSpec& spec, int64_t version) {
  const int schema_version = int(spec.migrations.size());
  if (spec.read_only) {
    Fail(spec, "user_version", version == 0 ? "not initialised (" + spec.init_hint + ")"
                                            : "schema version " + std::to_string(version) + " needs a migration; open it read-write");
  }
  Transaction tx = Begin();
  db_.Exec("PRAGMA application_id = " + std::to_string(spec.application_id));
  // another process may have migrated meanwhile
  for (int64_t v = std::stoll(Scalar("PRAGMA user_version").value_or("0")); v < schema_version; ++v) {
    db_.Exec(spec.migrations[size_t(v)]);
    db_.Exec("PRAGMA user_version = " + std::to_string(v + 1));
  }
  tx.Commit();
}

}  // namespace hitf::memory::internal
