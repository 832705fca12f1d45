#include "memory/memory.h"

namespace hitf::memory {

std::optional<char> HistoryPolicy::TargetRegion(std::string_view user_id, std::string_view object_name) {
  const auto& map = TargetMap(user_id);
  auto it = map.find(std::string(object_name));
  if (it == map.end()) return std::nullopt;
  return it->second;
}

const std::map<std::string, char>& HistoryPolicy::TargetMap(std::string_view user_id) {
  const int64_t latest = store_.LatestSnapshotId(user_id);
  if (user_id != user_ || latest != latest_snapshot_) {
    map_.clear();
    for (const auto& [name, regions] : store_.Frequency(user_id)) {
      if (!regions.empty()) map_[name] = regions.front().region;  // Frequency sorts argmax first
    }
    user_ = std::string(user_id);
    latest_snapshot_ = latest;
    ++recomputations_;
  }
  return map_;
}

}  // namespace hitf::memory
