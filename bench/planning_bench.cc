// The arm: IK, collision checks, motion plans and a whole pick-and-place through dynamics.
#include <benchmark/benchmark.h>

#include "planning/planning.h"

namespace hitf::planning {
namespace {

const sim::SceneManifest& Manifest() {
  static const sim::SceneManifest m = sim::SceneManifest::Resolve("desk_default");
  return m;
}
const sim::ObjectLibrary& Library() {
  static const sim::ObjectLibrary l = sim::ObjectLibrary::LoadDefault();
  return l;
}

// the desk with nothing on it (one object parked off it)
sim::World EmptyDesk() {
  sim::WorldOptions o;
  o.objects = {{Library().objects().front().name, std::nullopt, std::nullopt, true}};
  return sim::World::Build(Manifest(), Library(), o);
}

// pre-grasp poses (8 cm above each object's top) over the default desk with its ten objects
std::vector<sim::ArmJoints> PregraspGoals(const sim::World& world, const sim::ArmKinematics& kin) {
  std::vector<sim::ArmJoints> goals;
  for (const auto& name : world.ObjectNames()) {
    const SeenObject seen = SeenFromTruth(world, name);
    const Eigen::Vector3d p(seen.footprint.center_xy_m.x(), seen.footprint.center_xy_m.y(),
                            Manifest().desk.top_z_m + seen.height_m + 0.08);
    const IkResult r = SolveIk(kin, TopDownTool(p, seen.footprint.yaw_rad), ReadyPosture(world, p.head<2>()), ReadyPosture(world, p.head<2>()));
    if (r.ok()) goals.push_back(r.q);
  }
  return goals;
}

// one motion plan from home to a pre-grasp pose among the desk's objects (boxes from their true
// poses), as the arm executor makes it: the straight segment when free, else RRTConnect
void BM_PlanHomeToPregrasp_DeskDefault(benchmark::State& state) {
  sim::World world = sim::World::Build(Manifest(), Library());
  sim::ArmKinematics kin(world);
  CollisionChecker checker(kin, Manifest().desk);
  checker.SetObstacles(SeenOthersFromTruth(world, ""));
  const auto goals = PregraspGoals(world, kin);
  uint64_t seed = 0, planned = 0;
  for (auto _ : state) {
    const auto& goal = goals[seed % goals.size()];
    const PlanResult r = PlanJointPath(checker, world.arm().home_rad, goal, PlannerConfig{}, ++seed);
    planned += r.ok();
    benchmark::DoNotOptimize(r);
  }
  state.counters["planned_fraction"] = double(planned) / double(seed);
}
BENCHMARK(BM_PlanHomeToPregrasp_DeskDefault)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// a plan that needs the sampling planner: around a 30 cm wall between two low poses
void BM_PlanAroundWall_RRTConnect(benchmark::State& state) {
  sim::World world = EmptyDesk();
  sim::ArmKinematics kin(world);
  CollisionChecker checker(kin, Manifest().desk);
  checker.SetObstacles({{"wall", {{0.0, -0.1}, {0.02, 0.25}, 0.0}, 0.30}});
  const double top = Manifest().desk.top_z_m;
  const Eigen::Vector3d a(-0.25, 0.0, top + 0.05), b(0.25, 0.0, top + 0.05);
  const sim::ArmJoints qa = SolveIk(kin, TopDownTool(a, 0), ReadyPosture(world, a.head<2>()), ReadyPosture(world, a.head<2>())).q;
  const sim::ArmJoints qb = SolveIk(kin, TopDownTool(b, 0), ReadyPosture(world, b.head<2>()), ReadyPosture(world, b.head<2>())).q;
  uint64_t seed = 0, planned = 0;
  for (auto _ : state) {
    const PlanResult r = PlanJointPath(checker, qa, qb, PlannerConfig{}, ++seed);
    planned += r.ok();
    benchmark::DoNotOptimize(r);
  }
  state.counters["planned_fraction"] = double(planned) / double(seed);
}
BENCHMARK(BM_PlanAroundWall_RRTConnect)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_IkTopDown(benchmark::State& state) {
  sim::World world = EmptyDesk();
  sim::ArmKinematics kin(world);
  const Eigen::Vector3d p(0.2, 0.1, Manifest().desk.top_z_m + 0.05);
  for (auto _ : state) benchmark::DoNotOptimize(SolveIk(kin, TopDownTool(p, 0.3), world.arm().home_rad, ReadyPosture(world, p.head<2>())));
}
BENCHMARK(BM_IkTopDown)->Unit(benchmark::kMicrosecond);

void BM_CollisionCheck_DeskDefault(benchmark::State& state) {
  sim::World world = sim::World::Build(Manifest(), Library());
  sim::ArmKinematics kin(world);
  CollisionChecker checker(kin, Manifest().desk);
  checker.SetObstacles(SeenOthersFromTruth(world, ""));
  for (auto _ : state) benchmark::DoNotOptimize(checker.Valid(world.arm().home_rad));
}
BENCHMARK(BM_CollisionCheck_DeskDefault)->Unit(benchmark::kMicrosecond);

// a whole pick-and-place of the cup on the default desk through MuJoCo dynamics (a fresh world
// each time); real_time_factor = simulated seconds of the attempt per wall second
void BM_PickPlaceCup_DeskDefault(benchmark::State& state) {
  double sim_s = 0, wall_s = 0;
  int placed = 0, runs = 0;
  for (auto _ : state) {
    state.PauseTiming();
    sim::World world = sim::World::Build(Manifest(), Library());
    auto executor = MakeExecutor("arm");
    PlaceRequest r;
    r.object = "cup_white_ceramic";
    r.target_xy_m = {0.15, -0.1};
    r.seen = SeenFromTruth(world, r.object);
    r.obstacles = SeenOthersFromTruth(world, r.object);
    state.ResumeTiming();
    const ExecutionOutcome out = executor->Place(world, r);
    sim_s += out.sim_time_s, wall_s += out.wall_s;
    placed += out.ok(), ++runs;
  }
  state.counters["real_time_factor"] = wall_s > 0 ? sim_s / wall_s : 0;
  state.counters["placed_fraction"] = double(placed) / runs;
}
BENCHMARK(BM_PickPlaceCup_DeskDefault)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace
}  // namespace hitf::planning
