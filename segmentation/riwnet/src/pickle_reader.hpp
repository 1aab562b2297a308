#pragma once
// Private to riw::riwnet: reads the dict of tensors in a zip archive written by Python's
// torch.save or by torch::pickle_save.
//
// Why not torch::pickle_load: LibTorch 1.13's unpickler turns a Python collections.OrderedDict
// into None and rejects the BUILD of its _metadata, so `torch.save(model.state_dict())` files fail
// with "Expected GenericDict but got None" (pytorch/pytorch#100741, fixed only in 2.x). This reader
// understands the small pickle subset both writers produce for a dict of tensors.
#include <torch/torch.h>

#include <map>
#include <string>

namespace riw::riwnet::detail {

/// name -> tensor (tensors sharing a storage in the file share it here). Throws riw::Error
/// "PATH: ..." for a missing file, a non-archive, or a pickle that is not a dict of tensors.
std::map<std::string, torch::Tensor> readTensorArchive(const std::string& path);

}  // namespace riw::riwnet::detail
