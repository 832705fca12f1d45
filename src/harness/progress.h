// hitf_harness: progress reports of the long-running studies.
#pragma once

#include <functional>
#include <string>

namespace hitf::harness {

/// Progress of the studies: items done, items in all, what just finished.
using ProgressFn = std::function<void(int done, int total, const std::string& what)>;

}  // namespace hitf::harness
