#include <riw/core/error.hpp>
#include <riw/core/log.hpp>

#include <spdlog/sinks/stdout_color_sinks.h>

namespace riw {

void configureLogging(const std::string& level) {
  const auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off") throw Error("unknown log level '" + level + "'");
  // Logs go to stderr so stdout stays clean for tables and JSON.
  auto logger = spdlog::get("riw");
  if (!logger) logger = spdlog::stderr_color_mt("riw");
  spdlog::set_default_logger(logger);
  spdlog::set_level(lvl);
  spdlog::set_pattern("[%l] %v");
}

}  // namespace riw
