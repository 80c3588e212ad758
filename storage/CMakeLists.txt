# storage/: the Store interface and its SQLite implementation.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
add_library(verbd_storage STATIC
  codecs.cpp relational_codec.cpp schema.cpp sqlite_db.cpp writer.cpp sqlite_store.cpp
  verbs.cpp demonstrations.cpp models.cpp training_claims.cpp scenario_sets.cpp executions.cpp keys.cpp stats.cpp)
target_link_libraries(verbd_storage PUBLIC verbd_learn nlohmann_json::nlohmann_json PkgConfig::SQLITE3)
