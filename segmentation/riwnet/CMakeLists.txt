# riw::riwnet: the LibTorch segmenters (TorchScript now, RiWNet later). Built only with LibTorch.
file(GLOB_RECURSE RIW_RIWNET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
riw_library(riwnet
  SOURCES ${RIW_RIWNET_SOURCES}
  PUBLIC_DEPS riw::segmentation
  PRIVATE_DEPS ${TORCH_LIBRARIES})
