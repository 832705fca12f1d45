// The files an MJCF names (<include>, meshes, textures): MuJoCo reads them itself, with no size
// limit, so they are checked before it does. Private to sim/.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace hitf::sim::internal {

/// The largest MJCF, or file an MJCF names, that is read (the shipped scene is 10 kB, its arm 6 kB).
constexpr size_t kMaxMjcfBytes = size_t(16) << 20;

/// The values of every `attribute`="..." (or '...') in an MJCF text ("meshfile" is not "file").
std::vector<std::string> AttributeValues(std::string_view xml, std::string_view attribute);

/// Checks every file the MJCF text `xml` (read from `mjcf`) may make MuJoCo read: the name as
/// written, under the MJCF's folder and under each folder a meshdir, texturedir or assetdir
/// attribute names, must be a regular file of at most kMaxMjcfBytes (InputError naming it
/// otherwise, so /dev/zero or a huge file is refused before MuJoCo allocates for it). Included MJCF
/// is scanned the same way, `depth` counting the levels (8 at most).
void CheckReferencedFiles(const std::filesystem::path& mjcf, std::string_view xml, int depth = 0);

}  // namespace hitf::sim::internal
