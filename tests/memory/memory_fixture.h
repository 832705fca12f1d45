// Shared helpers for the memory tests: temporary databases and synthetic snapshots.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "memory/memory.h"

namespace hitf::memory::testing {

/// A fresh folder for this test (removed first if left over).
inline std::filesystem::path TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto dir = std::filesystem::temp_directory_path() /
             ("hitf_mem_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// A scene snapshot of `n` items named "<prefix>0".. with regions cycling through `regions`.
inline Record Snapshot(const std::string& user, int n, const std::string& regions = "ABCDEFGHI",
                       const std::string& prefix = "obj", double t = 1.7e9) {
  Record r;
  r.user_id = user;
  r.timestamp_unix_s = t;
  r.action_type = ActionType::kSceneSnapshot;
  r.episode = "ep";
  for (int i = 0; i < n; ++i) {
    Item it;
    it.object_name = prefix + std::to_string(i);
    it.tags = {{"color", "red"}, {"material", "glass"}};
    it.x_m = 0.1 * i;
    it.y_m = -0.1 * i;
    it.z_m = 0.75;
    it.region = regions.empty() ? 0 : regions[size_t(i) % regions.size()];
    it.bbox_px = std::array<double, 4>{1, 2, 3, 4};
    r.items.push_back(it);
  }
  return r;
}

}  // namespace hitf::memory::testing
