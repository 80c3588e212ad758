# storage/: the Store interface and its SQLite and PostgreSQL implementations.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
add_library(verbd_storage STATIC
  codecs.cpp relational_codec.cpp training_exclusions.cpp open_store.cpp
  schema.cpp sqlite_db.cpp writer.cpp sqlite_store.cpp
  verbs.cpp demonstrations.cpp models.cpp training_claims.cpp scenario_sets.cpp executions.cpp keys.cpp stats.cpp
  pg_db.cpp pg_schema.cpp pg_store.cpp
  pg_verbs.cpp pg_demonstrations.cpp pg_models.cpp pg_training_claims.cpp pg_scenario_sets.cpp pg_executions.cpp pg_keys.cpp)
target_link_libraries(verbd_storage PUBLIC verbd_learn nlohmann_json::nlohmann_json PkgConfig::SQLITE3 PkgConfig::LIBPQ)
