#include <algorithm>

#include "sim/sim.h"

namespace hitf::sim {
namespace {

Eigen::Vector2d Vec2(const JsonReader& r, std::string_view key) {
  auto v = r.Numbers(key, 2);
  return {v[0], v[1]};
}
Eigen::Vector3d Vec3(const JsonReader& r, std::string_view key) {
  auto v = r.Numbers(key, 3);
  return {v[0], v[1], v[2]};
}

// the desk's lettered regions from the manifest's region_grid: rows from the user's side (y max)
// to the robot's side, columns x min -> max
void ReadRegionGrid(const JsonReader& root, SceneManifest& m) {
  JsonReader grid = root.Child("region_grid");
  grid.RejectUnknownKeys({"_doc", "rows"});
  const auto& rows = grid.Child("rows").value();
  if (!rows.is_array() || rows.empty()) grid.Fail("rows", "expected a non-empty array of strings");
  const size_t nrow = rows.size();
  const size_t ncol = rows[0].is_string() ? rows[0].get<std::string>().size() : 0;
  const Eigen::Vector2d lo = m.desk.center_xy_m - 0.5 * m.desk.size_xy_m;
  const Eigen::Vector2d cell(m.desk.size_xy_m.x() / std::max<size_t>(ncol, 1), m.desk.size_xy_m.y() / nrow);
  for (size_t r = 0; r < nrow; ++r) {
    if (!rows[r].is_string() || rows[r].get<std::string>().size() != ncol || ncol == 0) {
      grid.Fail("rows", "every row must be a string of the same non-zero length");
    }
    const std::string letters = rows[r].get<std::string>();
    for (size_t c = 0; c < ncol; ++c) {
      DeskRegion reg;
      reg.letter = letters[c];
      if (m.desk.Region(reg.letter)) grid.Fail("rows", std::string("letter '") + reg.letter + "' appears twice");
      reg.min_xy_m = {lo.x() + c * cell.x(), lo.y() + (nrow - 1 - r) * cell.y()};
      reg.max_xy_m = reg.min_xy_m + cell;
      reg.center_xy_m = 0.5 * (reg.min_xy_m + reg.max_xy_m);
      m.desk.regions.push_back(reg);
    }
  }
  std::sort(m.desk.regions.begin(), m.desk.regions.end(),
            [](const DeskRegion& a, const DeskRegion& b) { return a.letter < b.letter; });
}

// the lighting presets and the default one
void ReadLighting(const JsonReader& root, SceneManifest& m) {
  JsonReader light = root.Child("lighting");
  light.RejectUnknownKeys({"default", "presets"});
  JsonReader presets = light.Child("presets");
  for (const auto& [name, unused] : presets.value().items()) {
    if (!IsSafeFileName(name)) presets.Fail(name, std::string("a preset name ") + std::string(kSafeFileNameRule));
    JsonReader p = presets.Child(name);
    p.RejectUnknownKeys({"light_scale", "headlight_ambient", "headlight_diffuse", "tint"});
    LightingPreset lp;
    lp.name = name;
    lp.light_scale = p.Number("light_scale");
    lp.headlight_ambient = p.Number("headlight_ambient");
    lp.headlight_diffuse = p.Number("headlight_diffuse");
    auto tint = p.Numbers("tint", 3);
    lp.tint = {float(tint[0]), float(tint[1]), float(tint[2])};
    for (float t : lp.tint) {
      if (t < 0 || t > 1) p.Fail("tint", "components must lie in [0, 1]");
    }
    if (lp.light_scale < 0 || lp.headlight_ambient < 0 || lp.headlight_diffuse < 0) {
      p.Fail("light_scale", "light levels must be non-negative");
    }
    m.lighting_presets[name] = lp;
  }
  m.default_lighting = light.String("default");
  if (!m.lighting_presets.count(m.default_lighting)) light.Fail("default", "names no preset");
}

// the scene's default objects, with their optional fixed poses
void ReadObjects(const JsonReader& root, SceneManifest& m) {
  JsonReader objects = root.Child("objects");
  if (!objects.value().is_array()) root.Fail("objects", "expected an array");
  for (size_t i = 0; i < objects.value().size(); ++i) {
    JsonReader o = objects.Element(i);
    o.RejectUnknownKeys({"name", "xy_m", "yaw_deg"});
    ObjectPlacement p;
    p.name = o.String("name");
    if (o.Has("xy_m")) p.xy_m = Vec2(o, "xy_m");
    if (o.Has("yaw_deg")) p.yaw_deg = o.Number("yaw_deg");
    m.objects.push_back(p);
  }
}

}  // namespace

SceneManifest SceneManifest::FromJsonFile(const std::filesystem::path& path) {
  const nlohmann::json json = ReadJsonFile(path);
  JsonReader root(json, path.string());
  root.RejectUnknownKeys({"name", "description", "mjcf", "desk", "region_grid", "cameras", "lighting", "arm",
                          "user", "objects"});
  SceneManifest m;
  m.manifest_path = path;
  m.name = root.String("name");
  m.description = root.String("description", "");
  m.mjcf_path = path.parent_path() / root.String("mjcf");

  JsonReader desk = root.Child("desk");
  desk.RejectUnknownKeys({"center_xy_m", "size_xy_m", "top_z_m"});
  m.desk.center_xy_m = Vec2(desk, "center_xy_m");
  m.desk.size_xy_m = Vec2(desk, "size_xy_m");
  m.desk.top_z_m = desk.Number("top_z_m");
  if (m.desk.size_xy_m.minCoeff() <= 0) desk.Fail("size_xy_m", "must be positive");

  ReadRegionGrid(root, m);

  JsonReader cams = root.Child("cameras");
  for (const auto& [name, unused] : cams.value().items()) {
    JsonReader c = cams.Child(name);
    c.RejectUnknownKeys({"width", "height"});
    const int64_t w = c.Integer("width"), h = c.Integer("height");
    if (w < 16 || w > 4096) c.Fail("width", "must lie in [16, 4096] pixels");
    if (h < 16 || h > 4096) c.Fail("height", "must lie in [16, 4096] pixels");
    m.camera_sizes[name] = {int(w), int(h)};
  }
  if (m.camera_sizes.empty()) root.Fail("cameras", "at least one camera is needed");

  ReadLighting(root, m);

  JsonReader arm = root.Child("arm");
  arm.RejectUnknownKeys({"home_deg", "gripper_open_m"});
  auto home = arm.Numbers("home_deg", 6);
  std::copy(home.begin(), home.end(), m.arm_home_deg.begin());
  m.gripper_open_m = arm.Number("gripper_open_m");

  JsonReader user = root.Child("user");
  user.RejectUnknownKeys({"seat_xyz_m", "away_xyz_m"});
  m.user_seat_xyz_m = Vec3(user, "seat_xyz_m");
  m.user_away_xyz_m = Vec3(user, "away_xyz_m");

  ReadObjects(root, m);
  return m;
}

std::vector<std::string> SceneManifest::ShippedSceneNames() {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(DataRoot() / "scenes")) {
    if (e.is_regular_file() && e.path().extension() == ".json") names.push_back(e.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

SceneManifest SceneManifest::Resolve(std::string_view name_or_path) {
  const std::string arg(name_or_path);
  const std::filesystem::path path(arg);
  const bool looks_like_path = arg.find('/') != std::string::npos || path.extension() == ".json" ||
                               path.extension() == ".xml";
  if (!looks_like_path) {
    const auto file = DataRoot() / "scenes" / (arg + ".json");
    if (!std::filesystem::exists(file)) {
      throw InputError(arg, "--scene",
                       "unknown scene (shipped scenes: " + JoinNames(ShippedSceneNames()) + "; or give a .json/.xml path)");
    }
    return FromJsonFile(file);
  }
  if (!std::filesystem::exists(path)) throw InputError(arg, "--scene", "no such file");
  if (path.extension() == ".xml") {
    SceneManifest m = FromJsonFile(DataRoot() / "scenes" / "desk_default.json");
    m.name = path.stem().string();
    m.description = "MJCF " + arg + " with desk_default's manifest";
    m.mjcf_path = std::filesystem::absolute(path);
    return m;
  }
  return FromJsonFile(path);
}

nlohmann::json SceneManifest::ToJson() const {
  nlohmann::json j;
  j["name"] = name;
  j["manifest"] = manifest_path.string();
  j["mjcf"] = mjcf_path.string();
  j["desk"] = {{"center_xy_m", {desk.center_xy_m.x(), desk.center_xy_m.y()}},
               {"size_xy_m", {desk.size_xy_m.x(), desk.size_xy_m.y()}},
               {"top_z_m", desk.top_z_m}};
  for (const auto& [letter, c] : desk.LetterToCoord()) {
    j["letter_to_coord"][std::string(1, letter)] = {c.x(), c.y(), c.z()};
  }
  for (const auto& [cam, size] : camera_sizes) j["cameras"][cam] = {{"width", size[0]}, {"height", size[1]}};
  for (const auto& [n, p] : lighting_presets) {
    j["lighting"][n] = {{"light_scale", p.light_scale},
                        {"headlight_ambient", p.headlight_ambient},
                        {"headlight_diffuse", p.headlight_diffuse},
                        {"tint", p.tint}};
  }
  j["default_lighting"] = default_lighting;
  for (const auto& o : objects) j["objects"].push_back(o.name);
  return j;
}

}  // namespace hitf::sim
