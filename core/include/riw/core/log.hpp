#pragma once
// Logging goes through spdlog; this only sets level and pattern once per process (apps call it).
#include <spdlog/spdlog.h>
#include <string>

namespace riw {
/// level: trace|debug|info|warn|error|off. Throws riw::Error on an unknown level.
void configureLogging(const std::string& level);
}  // namespace riw
