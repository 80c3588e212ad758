# api/: HTTP routes, JSON codecs, problem+json errors, the OpenAPI document.
# Debian's cpp-httplib is a compiled library: its cflags (OpenSSL, zlib,
# brotli support) must be used, or Request's layout differs from the .so's.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(OpenSSL REQUIRED)
add_library(verbd_api STATIC
  api.cpp auth.cpp classifier.cpp execution_routes.cpp executions.cpp graphviz.cpp metrics.cpp openapi.cpp
  offline_recognition.cpp problem.cpp recognition_models.cpp recognize_routes.cpp sse.cpp streams.cpp
  streams_routes.cpp trace_codec.cpp)
target_link_libraries(verbd_api
  PUBLIC verbd_storage verbd_recognize verbd_plan PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
  PRIVATE OpenSSL::Crypto)
