#include "harness/internal/simulated_user.h"

#include <algorithm>
#include <cmath>

#include "harness/rater.h"

namespace hitf::harness::internal {
namespace {

constexpr double kSettleAfterHumanS = 4.0;  // after a user's burst of moves: past the 3 s stillness window
constexpr double kAddedObjectLookS = 1.0;

}  // namespace

SimulatedUsers::SimulatedUsers(EpisodeState& state, Sensing& sensing)
    : s_(state), sensing_(sensing), rng_(SubSeed(state.base_seed, "harness.users")) {}

void SimulatedUsers::Act(int index, const EpisodeStep& step) {
  switch (step.kind) {
    case StepKind::kArrive: return Arrive(index, step);
    case StepKind::kSwap: return Swap(index, step);
    case StepKind::kLeave: return Leave();
    case StepKind::kArrange: return Arrange(step);
    case StepKind::kCorrect: return Correct();
    case StepKind::kClear: return Clear();
    case StepKind::kScatter: return Scatter(step);
    case StepKind::kAdd: return Add(step);
    case StepKind::kRemove: return Remove(step);
    case StepKind::kLighting: return Lighting(step);
    case StepKind::kWait: return sensing_.Wait(step.seconds);
    case StepKind::kTidy: throw std::logic_error("SimulatedUsers::Act: a tidy is the system's step");
  }
}

// a user sits down and starts a task
void SimulatedUsers::Arrive(int index, const EpisodeStep& step) {
  const UserProfile& u = s_.users.at(step.user);
  rng_.seed(SubSeed(s_.base_seed, "harness.users.step" + std::to_string(index)));
  s_.seated = u.user_id;
  s_.added_this_task.clear();
  s_.world->SetFaceAppearance(u.face);
  s_.world->SetUserPresent(true);
  s_.pipeline->StartTask(s_.world->time_s());
  sensing_.Wait(1.0);
}

// another person takes the seat: no new task, nothing tells the pipeline but identity
void SimulatedUsers::Swap(int index, const EpisodeStep& step) {
  const UserProfile& u = s_.users.at(step.user);
  rng_.seed(SubSeed(s_.base_seed, "harness.users.step" + std::to_string(index)));
  s_.Event(s_.seated.value_or("?") + " gives the seat to " + u.user_id);
  s_.seated = u.user_id;
  s_.world->SetFaceAppearance(u.face);
  sensing_.Wait(1.0);
}

void SimulatedUsers::Leave() {
  s_.seated.reset();
  s_.world->SetUserPresent(false);
  sensing_.Wait(1.0);
}

// the seated user puts what is out of place in place, then the objects they bring along (no room:
// they stay away)
void SimulatedUsers::Arrange(const EpisodeStep& step) {
  const UserProfile& u = s_.users.at(*s_.seated);
  for (const auto& name : OnDesk()) {
    const auto state = s_.world->ObjectStateOf(name);
    if (state.region && *state.region == u.PreferredRegion(s_.library.Get(name)) && state.upright) continue;
    PutInPlace(u, name);
  }
  for (const auto& name : step.objects) PutInPlace(u, name);
  sensing_.Wait(kSettleAfterHumanS);
}

// the user moves what they rate 2 or less (where it rests) to where they want it
void SimulatedUsers::Correct() {
  const UserProfile& u = s_.users.at(*s_.seated);
  int moved = 0;
  for (const auto& name : OnDesk()) {
    if (Rate(u, s_.library.Get(name), s_.world->ObjectStateOf(name), true).likert > 2) continue;
    moved += PutInPlace(u, name);
  }
  if (moved) s_.Event(u.user_id + " corrects " + std::to_string(moved) + " object(s)");
  sensing_.Wait(kSettleAfterHumanS);
}

void SimulatedUsers::Clear() {
  for (const auto& name : OnDesk()) s_.world->ParkObject(name);
  sensing_.Wait(kAddedObjectLookS);
}

void SimulatedUsers::Scatter(const EpisodeStep& step) {
  auto names = OnDesk();
  std::shuffle(names.begin(), names.end(), rng_);
  const size_t k = size_t(std::lround(step.fraction * double(names.size())));
  for (size_t i = 0; i < k && i < names.size(); ++i) {
    if (auto spot = SpotAnywhere(names[i])) s_.world->SetObjectPose(names[i], spot->xy, spot->yaw);
    sensing_.Wait(0.5);
  }
  sensing_.Wait(kSettleAfterHumanS);
}

void SimulatedUsers::Add(const EpisodeStep& step) {
  s_.added_this_task.insert(step.object);
  if (auto spot = SpotAnywhere(step.object)) s_.world->SetObjectPose(step.object, spot->xy, spot->yaw);
  sensing_.Wait(kAddedObjectLookS);
}

void SimulatedUsers::Remove(const EpisodeStep& step) {
  s_.world->ParkObject(step.object);
  sensing_.Wait(kAddedObjectLookS);
}

// a run under a fixed lighting (--lighting) keeps it: the script's own switches are skipped
void SimulatedUsers::Lighting(const EpisodeStep& step) {
  if (!s_.options.lighting) s_.world->SetLighting(step.preset);
  sensing_.Wait(0.5);
}

// is there room for `name` with its origin at `xy` and yaw `yaw` among `others` (1 cm apart)?
bool SimulatedUsers::FreeAt(const std::string& name, const Eigen::Vector2d& xy, double yaw, const Obstacles& others) const {
  const sim::Footprint mine = s_.library.Get(name).FootprintAt(xy, yaw);
  if (!s_.world->manifest().desk.Contains(mine, 0.01)) return false;
  for (const auto& [_, theirs] : others) {
    if (mine.Overlaps(theirs, 0.01)) return false;
  }
  return true;
}

// where a user puts an object inside a region: near its middle with the user's jitter, roughly
// square to the desk
std::optional<SimulatedUsers::Spot> SimulatedUsers::SpotInRegion(const std::string& name, char region, double jitter) {
  const auto* cell = s_.world->manifest().desk.Region(region);
  std::normal_distribution<double> n(0, std::max(jitter, 1e-4)), turn(0, 8 * M_PI / 180);
  std::uniform_real_distribution<double> ux(cell->min_xy_m.x(), cell->max_xy_m.x()), uy(cell->min_xy_m.y(), cell->max_xy_m.y());
  const Obstacles others = s_.world->FootprintsOnDesk(name);
  for (int attempt = 0; attempt < 300; ++attempt) {
    // first near the middle, then anywhere in the cell
    const Eigen::Vector2d p = attempt < 40 ? Eigen::Vector2d(cell->center_xy_m + Eigen::Vector2d(n(rng_), n(rng_)))
                                           : Eigen::Vector2d(ux(rng_), uy(rng_));
    const double yaw = (attempt % 2) * M_PI / 2 + turn(rng_);
    // the footprint's centre (where the object counts as being) goes inside the cell
    const Eigen::Vector2d c = s_.library.Get(name).FootprintAt(p, yaw).center_xy_m;
    if (c.x() < cell->min_xy_m.x() || c.x() > cell->max_xy_m.x() || c.y() < cell->min_xy_m.y() || c.y() > cell->max_xy_m.y()) continue;
    if (FreeAt(name, p, yaw, others)) return Spot{p, yaw};
  }
  return std::nullopt;
}

std::optional<SimulatedUsers::Spot> SimulatedUsers::SpotAnywhere(const std::string& name) {
  const auto& desk = s_.world->manifest().desk;
  std::uniform_real_distribution<double> ux(desk.center_xy_m.x() - desk.size_xy_m.x() / 2, desk.center_xy_m.x() + desk.size_xy_m.x() / 2);
  std::uniform_real_distribution<double> uy(desk.center_xy_m.y() - desk.size_xy_m.y() / 2, desk.center_xy_m.y() + desk.size_xy_m.y() / 2);
  const Obstacles others = s_.world->FootprintsOnDesk(name);
  for (int attempt = 0; attempt < 400; ++attempt) {
    const Eigen::Vector2d p(ux(rng_), uy(rng_));
    const double yaw = Yaw();
    if (FreeAt(name, p, yaw, others)) return Spot{p, yaw};
  }
  return std::nullopt;
}

double SimulatedUsers::Yaw() { return std::uniform_real_distribution<double>(-M_PI, M_PI)(rng_); }

std::vector<std::string> SimulatedUsers::OnDesk() const {
  std::vector<std::string> out;
  for (const auto& state : s_.world->ObjectStates()) {
    if (state.on_desk) out.push_back(state.name);
  }
  return out;
}

// a user puts `name` in its preferred region; false when there is no room
bool SimulatedUsers::PutInPlace(const UserProfile& u, const std::string& name) {
  const char want = u.PreferredRegion(s_.library.Get(name));
  if (auto spot = SpotInRegion(name, want, u.arrange_jitter_m)) {
    s_.world->SetObjectPose(name, spot->xy, spot->yaw);
    sensing_.Wait(s_.options.human_move_s);
    return true;
  }
  s_.Event(u.user_id + " finds no room for " + name + " in " + std::string(1, want));
  return false;
}

}  // namespace hitf::harness::internal
