#include <riw/slam/version.hpp>
namespace riw::slam {
const char* version() { return "0.1.0"; }
}  // namespace riw::slam
