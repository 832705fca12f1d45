#include <algorithm>
#include <cmath>

#include "sim/sim.h"

namespace hitf::sim {
namespace {

// half extents of a part's axis-aligned box in the object frame (rotation included)
Eigen::Vector3d PartHalfExtents(const ObjectPart& p) {
  Eigen::Vector3d h;
  if (p.geom_type == "box" || p.geom_type == "ellipsoid") {
    h = {p.size[0], p.size[1], p.size[2]};
  } else if (p.geom_type == "cylinder") {
    h = {p.size[0], p.size[0], p.size[1]};
  } else if (p.geom_type == "capsule") {
    h = {p.size[0], p.size[0], p.size[1] + p.size[0]};
  } else {  // sphere
    h = {p.size[0], p.size[0], p.size[0]};
  }
  const double k = M_PI / 180.0;
  // MuJoCo euler default sequence "xyz" (intrinsic rotations about moving axes)
  Eigen::Matrix3d r = (Eigen::AngleAxisd(p.euler_deg[0] * k, Eigen::Vector3d::UnitX()) *
                       Eigen::AngleAxisd(p.euler_deg[1] * k, Eigen::Vector3d::UnitY()) *
                       Eigen::AngleAxisd(p.euler_deg[2] * k, Eigen::Vector3d::UnitZ()))
                          .toRotationMatrix();
  return r.cwiseAbs() * h;
}

size_t SizeCount(const std::string& type) {
  if (type == "box" || type == "ellipsoid") return 3;
  if (type == "cylinder" || type == "capsule") return 2;
  return 1;
}

std::vector<ObjectPart> ReadParts(const JsonReader& cat, const std::map<std::string, Rgb>& colors,
                                  const std::map<std::string, MaterialLook>& materials) {
  std::vector<ObjectPart> parts;
  const JsonReader list = cat.Child("parts");
  if (!list.value().is_array() || list.value().empty()) cat.Fail("parts", "expected a non-empty array");
  for (size_t i = 0; i < list.value().size(); ++i) {
    JsonReader pr = list.Element(i);
    pr.RejectUnknownKeys({"type", "size", "pos", "euler", "color", "material"});
    ObjectPart part;
    part.geom_type = pr.String("type");
    static const char* kTypes[] = {"box", "cylinder", "capsule", "sphere", "ellipsoid"};
    if (std::none_of(std::begin(kTypes), std::end(kTypes), [&](const char* t) { return part.geom_type == t; })) {
      pr.Fail("type", "unknown primitive '" + part.geom_type + "' (valid: box, cylinder, capsule, sphere, ellipsoid)");
    }
    auto size = pr.Numbers("size", SizeCount(part.geom_type));
    for (size_t k = 0; k < size.size(); ++k) {
      // a part below a tenth of a millimetre vanishes in MuJoCo's contacts and the renderer
      if (!(size[k] >= 1e-4 && size[k] <= 1.0)) pr.Fail("size", "sizes (half-extents and radii) must lie in [0.0001, 1] metres");
      part.size[k] = size[k];
    }
    auto pos = pr.Numbers("pos", 3);
    for (double p : pos) {
      if (!(std::abs(p) <= 1.0)) pr.Fail("pos", "each coordinate must lie in [-1, 1] metres of the object's origin");
    }
    std::copy(pos.begin(), pos.end(), part.pos_m.begin());
    if (pr.Has("euler")) {
      auto e = pr.Numbers("euler", 3);
      std::copy(e.begin(), e.end(), part.euler_deg.begin());
    }
    part.color = pr.String("color", "main");
    if (part.color != "main" && part.color != "accent" && !colors.count(part.color)) {
      pr.Fail("color", "unknown colour '" + part.color + "' (use main, accent or a vocabulary colour)");
    }
    part.material = pr.String("material", "");
    if (!part.material.empty() && !materials.count(part.material)) {
      pr.Fail("material", "unknown material '" + part.material + "'");
    }
    parts.push_back(part);
  }
  return parts;
}

}  // namespace

double ObjectInfo::FootprintRadius() const {
  return std::hypot(std::abs(bbox_center_m[0]) + size_m[0] / 2, std::abs(bbox_center_m[1]) + size_m[1] / 2);
}

Footprint ObjectInfo::FootprintAt(const Eigen::Vector2d& xy_m, double yaw_rad) const {
  const Eigen::Rotation2Dd r(yaw_rad);
  Footprint f;
  f.center_xy_m = xy_m + r * Eigen::Vector2d(bbox_center_m[0], bbox_center_m[1]);
  f.half_extents_m = {size_m[0] / 2, size_m[1] / 2};
  f.yaw_rad = yaw_rad;
  return f;
}

std::map<std::string, std::string> ObjectInfo::Attributes() const {
  return {{"category", category}, {"color", color}, {"shape", shape}, {"material", material}, {"function", function}};
}

ObjectLibrary ObjectLibrary::Load(const std::filesystem::path& library_json,
                                  const std::filesystem::path& vocab_dir) {
  ObjectLibrary lib;
  lib.source_ = library_json;

  const auto colors_path = vocab_dir / "colors.json";
  const nlohmann::json colors_json = ReadJsonFile(colors_path);
  JsonReader colors(colors_json, colors_path.string());
  colors.RejectUnknownKeys({"_doc", "colors"});
  for (const auto& [name, value] : colors.Child("colors").value().items()) {
    auto rgb = colors.Child("colors").Numbers(name, 3);
    for (double c : rgb) {
      if (c < 0 || c > 1) colors.Child("colors").Fail(name, "colour components must lie in [0, 1]");
    }
    lib.colors_[name] = {float(rgb[0]), float(rgb[1]), float(rgb[2])};
  }

  const auto materials_path = vocab_dir / "materials.json";
  const nlohmann::json materials_json = ReadJsonFile(materials_path);
  JsonReader materials(materials_json, materials_path.string());
  materials.RejectUnknownKeys({"_doc", "materials"});
  for (const auto& [name, unused] : materials.Child("materials").value().items()) {
    JsonReader m = materials.Child("materials").Child(name);
    m.RejectUnknownKeys({"specular", "shininess", "reflectance", "alpha", "friction"});
    MaterialLook look;
    look.name = name;
    look.specular = float(m.Number("specular"));
    look.shininess = float(m.Number("shininess"));
    look.reflectance = float(m.Number("reflectance"));
    look.alpha = float(m.Number("alpha"));
    look.friction = m.Number("friction");
    if (look.alpha <= 0 || look.alpha > 1) m.Fail("alpha", "must lie in (0, 1]");
    if (look.friction <= 0) m.Fail("friction", "must be positive");
    lib.materials_[name] = look;
  }

  const nlohmann::json json = ReadJsonFile(library_json);
  JsonReader root(json, library_json.string());
  root.RejectUnknownKeys({"_doc", "categories", "objects"});

  struct Category {
    std::string shape, function, accent;
    std::vector<ObjectPart> parts;
  };
  std::map<std::string, Category> categories;
  JsonReader cats = root.Child("categories");
  for (const auto& [name, unused] : cats.value().items()) {
    JsonReader c = cats.Child(name);
    c.RejectUnknownKeys({"shape", "function", "accent", "parts"});
    Category cat{c.String("shape"), c.String("function"), c.String("accent"), ReadParts(c, lib.colors_, lib.materials_)};
    if (!lib.colors_.count(cat.accent)) c.Fail("accent", "unknown colour '" + cat.accent + "'");
    categories[name] = std::move(cat);
  }

  JsonReader objects = root.Child("objects");
  if (!objects.value().is_array()) root.Fail("objects", "expected an array");
  for (size_t i = 0; i < objects.value().size(); ++i) {
    JsonReader o = objects.Element(i);
    o.RejectUnknownKeys({"name", "category", "color", "accent", "material", "shape", "function", "mass_kg", "scale"});
    ObjectInfo info;
    info.name = o.String("name");
    if (info.name.empty() || info.name.find_first_of(" /\"<>&'") != std::string::npos) {
      o.Fail("name", "object names must be non-empty and free of spaces, '/', quotes and markup");
    }
    if (lib.Find(info.name)) o.Fail("name", "duplicate object name '" + info.name + "'");
    info.category = o.String("category");
    auto cat = categories.find(info.category);
    if (cat == categories.end()) o.Fail("category", "unknown category '" + info.category + "'");
    info.color = o.String("color");
    if (!lib.colors_.count(info.color)) o.Fail("color", "unknown colour '" + info.color + "'");
    info.accent_color = o.String("accent", cat->second.accent);
    if (!lib.colors_.count(info.accent_color)) o.Fail("accent", "unknown colour '" + info.accent_color + "'");
    info.material = o.String("material");
    if (!lib.materials_.count(info.material)) o.Fail("material", "unknown material '" + info.material + "'");
    info.shape = o.String("shape", cat->second.shape);
    info.function = o.String("function", cat->second.function);
    info.mass_kg = o.Number("mass_kg");
    if (!(info.mass_kg > 0 && info.mass_kg < 20)) o.Fail("mass_kg", "must lie in (0, 20) kg");
    const double scale = o.Number("scale", 1.0);
    if (!(scale > 0.2 && scale < 5)) o.Fail("scale", "must lie in (0.2, 5)");

    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
    for (ObjectPart part : cat->second.parts) {
      for (auto& s : part.size) s *= scale;
      for (auto& p : part.pos_m) p *= scale;
      if (part.color == "main") part.color = info.color;
      if (part.color == "accent") part.color = info.accent_color;
      if (part.material.empty()) part.material = info.material;
      const Eigen::Vector3d c(part.pos_m[0], part.pos_m[1], part.pos_m[2]);
      const Eigen::Vector3d h = PartHalfExtents(part);
      lo = lo.cwiseMin(c - h);
      hi = hi.cwiseMax(c + h);
      info.parts.push_back(part);
    }
    if (lo.z() < -1e-6) o.Fail("category", "parts of '" + info.category + "' reach below the desk surface (z < 0)");
    for (int k = 0; k < 3; ++k) {
      info.size_m[k] = hi[k] - lo[k];
      info.bbox_center_m[k] = 0.5 * (hi[k] + lo[k]);
    }
    lib.objects_.push_back(std::move(info));
  }
  return lib;
}

ObjectLibrary ObjectLibrary::LoadDefault() {
  const auto root = DataRoot();
  return Load(root / "scenes" / "objects" / "library.json", root / "assets" / "vocab");
}

const ObjectInfo* ObjectLibrary::Find(std::string_view name) const {
  for (const auto& o : objects_) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

std::vector<std::string> ObjectLibrary::ClosestNames(std::string_view name, size_t n) const {
  std::vector<std::pair<size_t, std::string>> close;
  for (const auto& o : objects_) close.emplace_back(EditDistance(name, o.name), o.name);
  std::sort(close.begin(), close.end());
  std::vector<std::string> out;
  for (size_t i = 0; i < std::min(n, close.size()); ++i) out.push_back(close[i].second);
  return out;
}

const ObjectInfo& ObjectLibrary::Get(std::string_view name) const {
  if (const ObjectInfo* o = Find(name)) return *o;
  throw InputError("object library", "object", "unknown object '" + std::string(name) + "' (closest: " +
                                                   JoinNames(ClosestNames(name, 3)) + "; `hitf objects` lists all)");
}

}  // namespace hitf::sim
