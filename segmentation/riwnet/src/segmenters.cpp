#include <riw/riwnet/riwnet_segmenter.hpp>
#include <riw/riwnet/torchscript_segmenter.hpp>

namespace riw::riwnet {

void registerSegmenters(SegmenterRegistry& registry) {
  registry.add("torchscript", [](const SegmenterOptions& o) {
    return std::make_unique<TorchScriptSegmenter>(torchScriptConfigFromOptions(o));
  }, /*threaded=*/true);
  registry.add("riwnet", [](const SegmenterOptions& o) {
    return std::make_unique<RiWNetSegmenter>(riwnetConfigFromOptions(o));
  }, /*threaded=*/true);
}

}  // namespace riw::riwnet
