#pragma once
// Process settings that LibTorch on CPU needs to run at speed; call once before inference or
// training (segmenter, trainer, benchmarks).
namespace riw::riwnet {

/// Sets LibTorch's intra-op threads (threads <= 0: all cores; Debian's build uses one unless
/// told) and keeps freed memory in glibc's heap: returning it to the system after every forward
/// pass made inference 20-40 % slower in page faults (measured: 950 -> 650 ms at 256x832).
void configureRuntime(int threads);

}  // namespace riw::riwnet
