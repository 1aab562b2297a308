#pragma once
// Background threads of the pipeline run below the tracking thread, which sets the frame rate.

namespace riw::slam {

/// Lowers the calling thread's scheduling priority by `increment` nice levels (capped at 19).
/// On Linux nice values are per thread, and threads it creates later (a LibTorch segmenter's
/// OpenMP team) inherit them. Best effort: an increment <= 0 or a failing call changes nothing.
void lowerThreadPriority(int increment);

}  // namespace riw::slam
