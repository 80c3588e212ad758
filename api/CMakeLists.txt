# api/: HTTP routes, JSON codecs, problem+json errors, the OpenAPI document.
# Debian's cpp-httplib is a compiled library: its cflags (OpenSSL, zlib,
# brotli support) must be used, or Request's layout differs from the .so's.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(OpenSSL REQUIRED)
add_library(verbd_api STATIC
  api.cpp input.cpp views.cpp ids.cpp idempotency.cpp problem.cpp auth.cpp metrics.cpp sse.cpp trace_codec.cpp
  classifier.cpp recognition_models.cpp offline_recognition.cpp streams.cpp graphviz.cpp openapi.cpp
  verbs_routes.cpp models_routes.cpp demonstrations_routes.cpp classify_routes.cpp scenarios_routes.cpp
  recognize_routes.cpp streams_routes.cpp executions_routes.cpp episodes_routes.cpp operations_routes.cpp)
target_link_libraries(verbd_api
  PUBLIC verbd_jobs verbd_storage verbd_recognize verbd_plan PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
  PRIVATE OpenSSL::Crypto)
# Work limits and the memory budget (finding 2 of issue #17).
target_sources(verbd_api PRIVATE limits.cpp memory_budget.cpp)
# Read-your-writes of training: ?wait=, the "training" member of writes (issue #16).
target_sources(verbd_api PRIVATE training.cpp)
