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
# Strong ETags and If-None-Match, shared by the model and the UI routes.
target_sources(verbd_api PRIVATE etag.cpp)
# The web UI (issue #19): clients/web/ embedded in the binary, served at /ui/.
file(GLOB_RECURSE VERBD_UI_FILES CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/clients/web/*")
add_custom_command(
  OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/ui_assets_data.cpp"
  COMMAND "${CMAKE_COMMAND}" -DSRC=${CMAKE_SOURCE_DIR}/clients/web
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/ui_assets_data.cpp -P ${CMAKE_SOURCE_DIR}/cmake/embed_ui.cmake
  DEPENDS ${VERBD_UI_FILES} "${CMAKE_SOURCE_DIR}/cmake/embed_ui.cmake"
  COMMENT "Embedding the web UI (clients/web/)")
target_sources(verbd_api PRIVATE ui_assets.cpp ui_routes.cpp "${CMAKE_CURRENT_BINARY_DIR}/ui_assets_data.cpp")
