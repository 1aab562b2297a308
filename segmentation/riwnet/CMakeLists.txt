# riw::riwnet: the RiWNet network (backbones, necks, attention, ConvLSTM, SOLOv2 head, losses,
# post-processing, model files, TorchScript export) and the LibTorch segmenters. Built only
# with LibTorch; its public headers include LibTorch's, so LibTorch is a public dependency.
file(GLOB_RECURSE RIW_RIWNET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
riw_library(riwnet
  SOURCES ${RIW_RIWNET_SOURCES}
  PUBLIC_DEPS riw::segmentation riw::lidar_motion riw::datasets ${TORCH_LIBRARIES})
# `model=default` of the riwnet segmenter: the model committed with the sources.
target_compile_definitions(riw_riwnet PRIVATE RIW_RIWNET_DEFAULT_MODEL="${CMAKE_CURRENT_SOURCE_DIR}/models/default.pt")
# LibTorch's headers dominate the build (about 20 s of parsing per source file): parse them once.
target_precompile_headers(riw_riwnet PRIVATE <torch/torch.h>)
