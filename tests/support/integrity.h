// integrity_check(path): what `PRAGMA integrity_check` says about a SQLite
// file ("ok" when sound), read on a fresh connection on the default VFS;
// for tests that check a database after faults or crashes. Stateless; an
// error opening or reading the file comes back as its message.
#pragma once

#include <sqlite3.h>

#include <string>

namespace verbd::testing {

inline std::string integrity_check(const std::string& path) {
  sqlite3* db = nullptr;
  std::string out;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    out = "cannot open " + path + ": " + (db ? sqlite3_errmsg(db) : "out of memory");
    sqlite3_close(db);
    return out;
  }
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &st, nullptr) == SQLITE_OK &&
      sqlite3_step(st) == SQLITE_ROW) {
    out = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
  } else {
    out = sqlite3_errmsg(db);
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return out;
}

}  // namespace verbd::testing
