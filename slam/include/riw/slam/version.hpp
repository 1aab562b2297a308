#pragma once
namespace riw::slam {
/// Library version, "MAJOR.MINOR.PATCH".
const char* version();
}  // namespace riw::slam
