#include "server/json_log.h"

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

namespace verbd::server {

api::LogSink make_json_logger(const std::string& level) {
  auto logger = spdlog::stderr_logger_mt("verbd");
  logger->set_pattern(R"({"time":"%Y-%m-%dT%H:%M:%S.%eZ","level":"%l",%v})", spdlog::pattern_time_type::utc);
  logger->set_level(spdlog::level::from_str(level));
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
  return [logger](api::LogLevel l, const nlohmann::json& record) {
    const auto lvl = l == api::LogLevel::kDebug  ? spdlog::level::debug
                     : l == api::LogLevel::kInfo ? spdlog::level::info
                     : l == api::LogLevel::kWarn ? spdlog::level::warn
                                                 : spdlog::level::err;
    if (!logger->should_log(lvl)) return;
    std::string body = record.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    // The record's members go inside the pattern's object: drop its braces.
    if (body.size() < 2 || body == "{}") body = "{\"msg\":\"\"}";
    logger->log(lvl, "{}", std::string_view(body).substr(1, body.size() - 2));
  };
}

}  // namespace verbd::server
