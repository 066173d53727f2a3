#pragma once
// The primitive database's schema and its migrations. Version in PRAGMA user_version, the file
// marked as ours with PRAGMA application_id so that a foreign SQLite file is refused rather than
// altered. Every connection: foreign keys on, WAL, a busy timeout.
#include <SQLiteCpp/Database.h>

#include <string>

namespace mppi::db {

constexpr int kSchemaVersion = 4;
/// A read-only connection also reads files this old: the migrations since add triggers for
/// writers only, and a course_flight table a reader without it treats as empty (the shipped
/// data/primitives.db is kept at the current version).
constexpr int kOldestReadableSchemaVersion = 2;
constexpr int kApplicationId = 0x4D505031;  // "MPP1"
constexpr int kBusyTimeoutMs = 5000;

enum class OpenMode { kReadOnly, kReadWrite, kCreate };

/// Opens (and for kCreate/kReadWrite migrates) a primitive database. Throws std::runtime_error
/// with a clear message for a missing, corrupt, foreign or too new file. kReadOnly of a file in a
/// folder this process cannot write opens it immutable (see opensImmutable).
SQLite::Database openPrimitiveDatabase(const std::string& path, OpenMode mode);

/// Migrates a file of an older schema version in place when this process can write it, and
/// returns the version it had (0 when it was current or could not be written; nothing changes
/// then). The server calls it at start-up: a file served as it was (version 2, no delete
/// triggers) left orphan bins behind every DELETE a curator made with the sqlite3 shell.
int migrateIfOlder(const std::string& path);

/// Whether a kReadOnly open of `path` reads it immutable: its folder cannot be written and no
/// -shm exists, so no writer can be at work and SQLite could not make the -shm a read needs.
bool opensImmutable(const std::string& path);

/// Applies every migration from the file's version up to kSchemaVersion in one transaction.
void migrate(SQLite::Database& db);

}  // namespace mppi::db
