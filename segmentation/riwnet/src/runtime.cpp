#include <riw/riwnet/runtime.hpp>

#include <ATen/Parallel.h>
#include <malloc.h>

#include <thread>

namespace riw::riwnet {

void configureRuntime(int threads) {
  const int n = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  at::set_num_threads(n);
  // Blocks up to 32 MB (glibc's maximum) come from the heap instead of fresh mmaps, and the heap
  // is trimmed only past 1 GB free, so a forward pass reuses the pages of the previous one.
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024);
}

}  // namespace riw::riwnet
