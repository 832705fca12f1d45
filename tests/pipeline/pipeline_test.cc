// The decision rule without rendering: scene events from hand-made observations, the target
// resolver, and the pipeline's use of α, β, the history map and the reasoner.
#include <unistd.h>

#include <gtest/gtest.h>

#include "pipeline/pipeline.h"
#include "sim/sim.h"

namespace hitf::pipeline {
namespace {

// a detection of `label` at (x, y); a "category" entry becomes the detector's class word
perception::Detection Det(const std::string& label, double x, double y, std::map<std::string, std::string> tags = {}) {
  perception::Detection d;
  d.label = label;
  if (auto it = tags.find("category"); it != tags.end()) {
    d.class_name = it->second;
    tags.erase(it);
  }
  d.tags = std::move(tags);
  d.position_world_m = {x, y, 0.75};
  d.footprint.center_xy_m = {x, y};
  d.footprint.half_extents_m = {0.04, 0.04};
  return d;
}

void MoveTo(perception::Detection& d, const Eigen::Vector2d& xy) {
  d.position_world_m.head<2>() = xy;
  d.footprint.center_xy_m = xy;
}

perception::Observation Obs(double t, std::vector<perception::Detection> dets) {
  perception::Observation o;
  o.sim_time_s = t;
  o.detections = std::move(dets);
  return o;
}

std::vector<SceneEventKind> Kinds(const std::vector<SceneEvent>& events) {
  std::vector<SceneEventKind> k;
  for (const auto& e : events) k.push_back(e.kind);
  return k;
}

TEST(SceneEventTracker, FollowsThePapersWindows) {
  SceneEventTracker t;
  t.StartTask(0);
  auto e = t.Update(Obs(0, {Det("a", 0, 0), Det("b", 0.2, 0)}));
  ASSERT_EQ(Kinds(e), std::vector<SceneEventKind>{SceneEventKind::kInitial});
  EXPECT_EQ(e[0].objects, (std::vector<std::string>{"a", "b"}));
  // inside the 5 s grace a first sighting joins the initial scene
  e = t.Update(Obs(2, {Det("a", 0, 0), Det("b", 0.2, 0), Det("c", -0.2, 0)}));
  EXPECT_TRUE(Kinds(e) == std::vector<SceneEventKind>{} || Kinds(e) == std::vector<SceneEventKind>{SceneEventKind::kInitial}) << e.size();
  EXPECT_TRUE(t.new_objects().empty());
  // after it, a first sighting is O_new; c, put down after the first look, changed the scene, which
  // has now been still for 3 s
  e = t.Update(Obs(6, {Det("a", 0, 0), Det("b", 0.2, 0), Det("c", -0.2, 0), Det("d", 0, 0.2)}));
  ASSERT_EQ(Kinds(e), (std::vector<SceneEventKind>{SceneEventKind::kNew, SceneEventKind::kChanged}));
  EXPECT_EQ(e[0].objects, std::vector<std::string>{"d"});
  // a 1 cm jitter is no move; 5 cm is
  e = t.Update(Obs(6.5, {Det("a", 0.01, 0), Det("b", 0.2, 0), Det("c", -0.2, 0), Det("d", 0, 0.2)}));
  EXPECT_TRUE(e.empty());
  e = t.Update(Obs(7, {Det("a", 0.06, 0), Det("b", 0.2, 0), Det("c", -0.2, 0), Det("d", 0, 0.2)}));
  ASSERT_EQ(Kinds(e), std::vector<SceneEventKind>{SceneEventKind::kMoved});
  EXPECT_EQ(e[0].objects, std::vector<std::string>{"a"});
  // I_changed only after 3 s of stillness
  const auto still = std::vector<perception::Detection>{Det("a", 0.06, 0), Det("b", 0.2, 0), Det("c", -0.2, 0), Det("d", 0, 0.2)};
  EXPECT_TRUE(t.Update(Obs(8, still)).empty());
  EXPECT_TRUE(t.Update(Obs(9.5, still)).empty());
  e = t.Update(Obs(10, still));
  ASSERT_EQ(Kinds(e), std::vector<SceneEventKind>{SceneEventKind::kChanged});
  EXPECT_EQ(e[0].objects.size(), 4u);
  EXPECT_TRUE(t.Update(Obs(14, still)).empty());  // once per change
  // a label is new once per task: gone and back is a move, not O_new
  t.Update(Obs(15, {Det("a", 0.06, 0), Det("b", 0.2, 0), Det("c", -0.2, 0)}));
  e = t.Update(Obs(16, still));
  EXPECT_EQ(Kinds(e), std::vector<SceneEventKind>{SceneEventKind::kMoved});
  // a new task forgets
  t.StartTask(20);
  e = t.Update(Obs(20, still));
  EXPECT_EQ(Kinds(e), std::vector<SceneEventKind>{SceneEventKind::kInitial});
  EXPECT_TRUE(t.new_objects().empty());
}

geometry::Desk TestDesk() { return sim::SceneManifest::Resolve("desk_default").desk; }

TEST(TargetResolver, FindsFreeSpotsBesideAnchorsAndInRegions) {
  const geometry::Desk desk = TestDesk();
  TargetResolver r(desk);
  const Eigen::Vector2d e = desk.LetterToCoord().at('E').head<2>();
  std::vector<perception::Detection> scene = {Det("anchor", e.x(), e.y()), Det("obj", -0.45, -0.3)};
  auto t = r.NextTo("obj", "anchor", scene);
  ASSERT_TRUE(t.found) << t.reason;
  EXPECT_EQ(t.region, 'E');
  EXPECT_NEAR((t.xy_m - e).norm(), 0.04 + 0.04 + 0.015 + 0.005, 1e-9);  // the lateral offset of both widths
  // block the first side: it takes another
  scene.push_back(Det("block", t.xy_m.x(), t.xy_m.y()));
  auto t2 = r.NextTo("obj", "anchor", scene);
  ASSERT_TRUE(t2.found);
  EXPECT_GT((t2.xy_m - t.xy_m).norm(), 0.05);
  EXPECT_FALSE(r.NextTo("obj", "missing", scene).found);
  // a region: letter_to_coord when free, inside the cell otherwise
  auto in = r.InRegion("obj", 'A', scene);
  ASSERT_TRUE(in.found);
  EXPECT_EQ(desk.RegionAt(in.xy_m.x(), in.xy_m.y()), 'A');
  auto in_e = r.InRegion("obj", 'E', scene);
  ASSERT_TRUE(in_e.found);
  EXPECT_EQ(desk.RegionAt(in_e.xy_m.x(), in_e.xy_m.y()), 'E');
  for (const auto& d : scene) {
    if (d.label != "obj") {
      EXPECT_GE((d.position_world_m.head<2>() - in_e.xy_m).norm(), 0.08 + 0.015 - 1e-9);
    }
  }
  // a full region has no spot
  std::vector<perception::Detection> full = {Det("obj", -0.45, -0.3)};
  const auto* cell = desk.Region('I');
  for (double x = cell->min_xy_m.x(); x <= cell->max_xy_m.x(); x += 0.05)
    for (double y = cell->min_xy_m.y(); y <= cell->max_xy_m.y(); y += 0.05) full.push_back(Det("f" + std::to_string(full.size()), x, y));
  EXPECT_FALSE(r.InRegion("obj", 'I', full).found);
}

// a robot that cannot reach past x = `max_x`, counting what it is asked
class ReachUpTo : public PlacementCheck {
 public:
  explicit ReachUpTo(double max_x) : max_x_(max_x) {}
  std::optional<std::string> WhyNot(const std::string&, const geometry::Footprint& at, const std::vector<perception::Detection>&,
                                    double) override {
    ++asked;
    if (at.center_xy_m.x() > max_x_) return "no_ik: out of reach";
    return std::nullopt;
  }
  int asked = 0;

 private:
  double max_x_;
};

TEST(TargetResolver, TakesTheRoomiestSpotTheRobotCanUse) {
  const geometry::Desk desk = TestDesk();
  TargetResolver r(desk);
  const auto* cell = desk.Region('E');
  const Eigen::Vector2d e = desk.LetterToCoord().at('E').head<2>();
  // an object at the region's centre: the spot keeps the most room from it
  std::vector<perception::Detection> scene = {Det("obj", -0.45, -0.3), Det("centre", e.x(), e.y())};
  const auto free = r.InRegion("obj", 'E', scene);
  ASSERT_TRUE(free.found) << free.reason;
  const double room = (free.xy_m - e).norm();
  EXPECT_GT(room, 0.08 + 0.015 + 0.04);  // well past the nearest free ring
  // a robot that reaches only the left half of the region: the spot is in that half
  ReachUpTo reach(e.x() - 0.02);
  r.SetCheck(&reach);
  const auto reachable = r.InRegion("obj", 'E', scene);
  ASSERT_TRUE(reachable.found) << reachable.reason;
  EXPECT_LE(reachable.xy_m.x(), e.x() - 0.02);
  EXPECT_GE(reachable.xy_m.x(), cell->min_xy_m.x());
  EXPECT_GT(reach.asked, 0);
  // a robot that reaches nothing of the region: no spot there, and the reason says why
  ReachUpTo none(cell->min_xy_m.x() - 0.05);
  r.SetCheck(&none);
  const auto refused = r.InRegion("obj", 'E', scene);
  EXPECT_FALSE(refused.found);
  EXPECT_NE(refused.reason.find("none the arm can use (no_ik: out of reach)"), std::string::npos) << refused.reason;
}

// a robot that can set "obj" down only once "w1" has left where it stands, and cannot move "w2"
class NeedsRoomFromW1 : public PlacementCheck {
 public:
  explicit NeedsRoomFromW1(Eigen::Vector2d w1_at) : w1_at_(std::move(w1_at)) {}
  std::optional<std::string> WhyNot(const std::string& object, const geometry::Footprint&, const std::vector<perception::Detection>& scene,
                                    double) override {
    if (object == "w2") return "no_ik: w2 is out of reach";
    if (object != "obj") return std::nullopt;
    for (const auto& d : scene) {
      if (d.label == "w1" && (d.footprint.center_xy_m - w1_at_).norm() < 1e-9) return "target_occupied: w1 is in the way";
    }
    return std::nullopt;
  }

 private:
  Eigen::Vector2d w1_at_;
};

TEST(TargetResolver, AFullRegionIsMadeRoomInOrTheNearestSpotIsTaken) {
  const geometry::Desk desk = TestDesk();
  TargetResolver r(desk);
  const auto* cell = desk.Region('E');
  const Eigen::Vector2d e = desk.LetterToCoord().at('E').head<2>();
  std::vector<perception::Detection> scene = {Det("obj", -0.45, -0.3), Det("w1", e.x() - 0.06, e.y()), Det("w2", e.x() + 0.06, e.y())};
  NeedsRoomFromW1 robot(scene[1].footprint.center_xy_m);
  r.SetCheck(&robot);
  EXPECT_FALSE(r.InRegion("obj", 'E', scene).found);
  // w1 slid aside within the region frees a spot; the move comes with the target
  const auto room = r.InRegionOrNearest("obj", 'E', scene);
  ASSERT_TRUE(room.found) << room.reason;
  EXPECT_EQ(room.region, 'E');
  ASSERT_EQ(room.make_room.size(), 1u);
  const auto& move = room.make_room.front();
  EXPECT_EQ(move.object, "w1");
  EXPECT_EQ(desk.RegionAt(move.xy_m.x(), move.xy_m.y()), 'E');
  const geometry::Footprint slid{move.xy_m, move.half_extents_m, move.yaw_rad}, placed{room.xy_m, room.half_extents_m, room.yaw_rad};
  EXPECT_FALSE(slid.Overlaps(placed, 0.015));
  EXPECT_FALSE(slid.Overlaps(scene[2].footprint, 0.015));
  // asked again without making room (after a slide that failed): w1 still stands in the way of
  // every spot, and no move is planned
  const auto again = r.InRegionOrNearest("obj", 'E', scene, 0, /*make_room=*/false);
  EXPECT_FALSE(again.found);
  EXPECT_TRUE(again.make_room.empty());
  EXPECT_NE(again.reason.find("; no other region has a spot"), std::string::npos) << again.reason;
  EXPECT_EQ(again.reason.find("no room could be made"), std::string::npos) << again.reason;
  // a region nothing can be placed in (a robot that reaches none of it): the nearest region it
  // reaches (B and H lie nearer, and as far right as E)
  ReachUpTo none(cell->min_xy_m.x() - 0.01);
  r.SetCheck(&none);
  const auto nearest = r.InRegionOrNearest("obj", 'E', scene);
  ASSERT_TRUE(nearest.found) << nearest.reason;
  EXPECT_TRUE(nearest.make_room.empty());
  EXPECT_EQ(nearest.region, 'D');
  EXPECT_NE(nearest.reason.find("the nearest spot is in region D"), std::string::npos) << nearest.reason;
}

TEST(ViewScene, NamesByClassWordAndNumbersNamesakesByPositionNotByLabel) {
  const auto desk = TestDesk();
  const auto c = desk.LetterToCoord();
  // the red cup is on the left, the blue one on the right: label order would say blue first
  std::vector<perception::Detection> scene = {Det("cup_blue_plastic", c.at('C').x(), c.at('C').y(), {{"category", "cup"}, {"color", "blue"}}),
                                              Det("cup_red_ceramic", c.at('A').x(), c.at('A').y(), {{"category", "cup"}, {"color", "red"}}),
                                              Det("pen_black_metal", c.at('E').x(), c.at('E').y(), {{"category", "pen"}})};
  const auto view = ViewScene(scene, desk, "pen_black_metal");
  ASSERT_EQ(view.objects.size(), 2u);
  EXPECT_EQ(view.objects[0].name, "cup");
  EXPECT_EQ(view.objects[0].location, "A");
  EXPECT_EQ(view.objects[1].name, "cup 2");
  EXPECT_EQ(view.label_of.at("cup"), "cup_red_ceramic");
  EXPECT_EQ(view.label_of.at("cup 2"), "cup_blue_plastic");
  for (const auto& o : view.objects) EXPECT_EQ(o.name.find('_'), std::string::npos);  // no library name
  EXPECT_EQ(ViewOf(scene[2]).name, "pen");
}

class PipelineTest : public testing::Test {
 protected:
  void SetUp() override {
    path_ = std::filesystem::temp_directory_path() / ("hitf_pipeline_test_" + std::to_string(getpid()) + ".db");
    for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path_.string() + s);
    store_.emplace(memory::Store::Open(path_));
    reasoner_ = reasoning::MakeReasoner({});
  }
  void TearDown() override {
    store_.reset();
    for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path_.string() + s);
  }
  // a desk arranged by colour: red at A, blue at I
  std::vector<perception::Detection> Arranged() {
    const auto coords = desk_.LetterToCoord();
    return {Det("red_mug", coords.at('A').x(), coords.at('A').y(), {{"color", "red"}, {"category", "mug"}}),
            Det("red_book", coords.at('A').x() + 0.1, coords.at('A').y(), {{"color", "red"}, {"category", "book"}}),
            Det("blue_pen", coords.at('I').x(), coords.at('I').y(), {{"color", "blue"}, {"category", "pen"}}),
            Det("blue_cup", coords.at('I').x() - 0.1, coords.at('I').y(), {{"color", "blue"}, {"category", "cup"}})};
  }
  // observe until I_changed has committed the arrangement for `user`
  void Settle(DecisionPipeline& p, std::vector<perception::Detection> scene, const std::string& user, double& t) {
    auto before = scene;  // everything 5 cm off first, so the arrangement is a change
    for (auto& d : before) MoveTo(d, d.position_world_m.head<2>() - Eigen::Vector2d(0, 0.05));
    p.Observe(Obs(t, before), user);
    for (int i = 0; i < 10; ++i) p.Observe(Obs(t += 0.5, scene), user);
  }
  geometry::Desk desk_ = TestDesk();
  std::filesystem::path path_;
  std::optional<memory::Store> store_;
  std::unique_ptr<reasoning::Reasoner> reasoner_;
};

TEST_F(PipelineTest, S3UsesTheHistoryForKnownObjectsAndTheReasonerForNewOnes) {
  DecisionPipeline p({reasoning::AblationConfig::kS3, {}, "test"}, *reasoner_, &*store_, desk_);
  double t = 0;
  p.StartTask(t);
  auto scene = Arranged();
  Settle(p, scene, "u1", t);
  ASSERT_GE(p.snapshots_committed(), 1);
  EXPECT_EQ(store_->History("u1").back().items.size(), 4u);
  // the mug is knocked to E; a red stapler appears after the grace
  MoveTo(scene[0], desk_.LetterToCoord().at('E').head<2>());
  scene.push_back(Det("red_stapler", 0.0, -0.25, {{"color", "red"}, {"category", "stapler"}}));
  t = std::max(t, 6.0);
  const auto obs = Obs(t += 0.5, scene);
  p.Observe(obs, "u1");
  ASSERT_TRUE(p.tracker().new_objects().count("red_stapler"));
  EXPECT_EQ(p.TidySet(obs).front(), "red_stapler");  // new ones first

  const auto mug = p.Decide("red_mug", obs, "u1");
  EXPECT_EQ(mug.source, "history");
  EXPECT_EQ(mug.decided_region, 'A');
  EXPECT_FALSE(mug.reasoning.has_value());
  ASSERT_TRUE(mug.target.found) << mug.target.reason;
  EXPECT_EQ(desk_.RegionAt(mug.target.xy_m.x(), mug.target.xy_m.y()), 'A');

  const auto stapler = p.Decide("red_stapler", obs, "u1");
  EXPECT_TRUE(stapler.is_new);
  EXPECT_EQ(stapler.source, "reasoner");
  ASSERT_TRUE(stapler.reasoning.has_value());
  EXPECT_EQ(stapler.decided_region, 'A') << stapler.reasoning->rationale;  // red things live at A
  EXPECT_EQ(p.alpha().Get(memory::keys::kRecommendedPositionFlag), nlohmann::json(1));
  EXPECT_EQ((*p.alpha().Get(memory::keys::kRecommendedPosition))["object"], "red_stapler");
  p.FinishTrigger(t);
  EXPECT_EQ(p.alpha().Get(memory::keys::kRecommend), nlohmann::json(0));

  const auto blue = p.Decide("blue_pen", obs, "u1");
  EXPECT_TRUE(blue.already_in_place);
}

TEST_F(PipelineTest, S1AndS2HaveNoHistoryAndAskTheReasonerForEverything) {
  for (auto config : {reasoning::AblationConfig::kS1, reasoning::AblationConfig::kS2}) {
    DecisionPipeline p({config, {}, "test"}, *reasoner_, &*store_, desk_);  // a store given to S1/S2 is not used
    double t = 0;
    p.StartTask(t);
    Settle(p, Arranged(), "u1", t);
    EXPECT_EQ(p.snapshots_committed(), 0);
    const auto obs = Obs(t += 0.5, Arranged());
    const auto d = p.Decide("red_mug", obs, "u1");
    EXPECT_EQ(d.source, "reasoner");
    ASSERT_TRUE(d.reasoning.has_value());
    EXPECT_EQ(d.memory_ms, 0);
    if (config == reasoning::AblationConfig::kS2) {
      EXPECT_EQ(d.decided_region, 'A') << d.reasoning->rationale;  // colour is visible
    }
  }
  EXPECT_FALSE(store_->FindUser("u1").has_value());  // nothing was ever stored
}

TEST_F(PipelineTest, AUserChangeFlushesTheCacheAndSwitchesHistories) {
  DecisionPipeline p({reasoning::AblationConfig::kS3, {}, "test"}, *reasoner_, &*store_, desk_);
  double t = 0;
  p.StartTask(t);
  Settle(p, Arranged(), "u1", t);
  // u2 keeps the mug at G
  auto other = Arranged();
  MoveTo(other[0], desk_.LetterToCoord().at('G').head<2>());
  Settle(p, other, "u2", t);
  p.alpha().Set(memory::keys::kRecommend, 1);
  p.Observe(Obs(t += 0.5, other), "u1");
  EXPECT_FALSE(p.alpha().Has(memory::keys::kRecommend));  // flushed by the change of user
  EXPECT_EQ(p.alpha().Get(memory::keys::kActiveUser), nlohmann::json("u1"));
  const auto obs = Obs(t += 0.5, other);
  EXPECT_EQ(p.Decide("red_mug", obs, "u1").decided_region, 'A');
  EXPECT_EQ(p.Decide("red_mug", obs, "u2").decided_region, 'G');
  EXPECT_EQ(p.alpha().Get(memory::keys::kActiveUser), nlohmann::json("u2"));
}

// the user arranges (u1) and then messes the desk while working: which settled scenes β keeps
TEST_F(PipelineTest, CommitPoliciesDecideWhetherAMessOutvotesTheArrangement) {
  auto messy = Arranged();
  MoveTo(messy[0], desk_.LetterToCoord().at('I').head<2>() + Eigen::Vector2d(0.08, 0.05));  // the red mug ends up at I
  for (auto policy : {CommitPolicy::kEveryChange, CommitPolicy::kTidyUps}) {
    store_.reset();
    for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path_.string() + s);
    store_.emplace(memory::Store::Open(path_));
    PipelineOptions o{reasoning::AblationConfig::kS3, {}, "test"};
    o.commit_policy = policy;
    DecisionPipeline p(o, *reasoner_, &*store_, desk_);
    double t = 0;
    p.StartTask(t);
    Settle(p, Arranged(), "u1", t);
    EXPECT_EQ(p.snapshots_committed(), 1);  // the desk as the user set it up
    for (int i = 0; i < 10; ++i) p.Observe(Obs(t += 0.5, messy), "u1");  // the mess, settled
    const auto mug = p.Decide("red_mug", Obs(t += 0.5, messy), "u1");
    if (policy == CommitPolicy::kEveryChange) {
      EXPECT_EQ(p.snapshots_committed(), 2);
      EXPECT_EQ(mug.decided_region, 'I');  // one arrangement, one mess: the tie goes to the latest, the mess
    } else {
      EXPECT_EQ(p.snapshots_committed(), 1);  // work in progress is not kept...
      EXPECT_EQ(mug.decided_region, 'A');     // ...so the user's own arrangement still decides
      p.Observe(Obs(t += 0.5, messy), std::nullopt);  // u1 leaves the desk messy: that is how they left it
      EXPECT_EQ(p.snapshots_committed(), 2);
    }
  }
  // tidy_ups: the scene that settles after a tidy (the robot's placements, the user's corrections) is kept
  PipelineOptions o{reasoning::AblationConfig::kS3, {}, "test"};
  o.commit_policy = CommitPolicy::kTidyUps;
  DecisionPipeline p(o, *reasoner_, &*store_, desk_);
  double t = 100;
  p.StartTask(t);
  p.Observe(Obs(t, messy), "u2");                                        // u2 sits down to a mess (O_initial),
  for (int i = 0; i < 10; ++i) p.Observe(Obs(t += 0.5, Arranged()), "u2");  // sets the desk up (kept),
  for (int i = 0; i < 10; ++i) p.Observe(Obs(t += 0.5, messy), "u2");       // then works (not kept)
  const int before = p.snapshots_committed();
  EXPECT_EQ(before, 1);
  p.FinishTrigger(t);
  for (int i = 0; i < 10; ++i) p.Observe(Obs(t += 0.5, Arranged()), "u2");  // the tidy's outcome, settled
  EXPECT_EQ(p.snapshots_committed(), before + 1);
  for (int i = 0; i < 10; ++i) p.Observe(Obs(t += 0.5, messy), "u2");  // a later mess is work in progress again
  EXPECT_EQ(p.snapshots_committed(), before + 1);
  // a change of user seen first by a decision still files the leaving user's desk under them
  {
    store_.reset();
    for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path_.string() + s);
    store_.emplace(memory::Store::Open(path_));
    DecisionPipeline q(o, *reasoner_, &*store_, desk_);
    double tq = 0;
    q.StartTask(tq);
    Settle(q, Arranged(), "u1", tq);
    q.Decide("red_mug", Obs(tq += 0.5, Arranged()), "u3");
    EXPECT_EQ(store_->History("u1").size(), 1u);
    EXPECT_TRUE(store_->History("u3").empty());
  }
  EXPECT_EQ(ParseCommitPolicy("tidy_ups"), CommitPolicy::kTidyUps);
  EXPECT_EQ(CommitPolicyName(CommitPolicy::kEveryChange), "every_change");
  EXPECT_THROW(ParseCommitPolicy("always"), InputError);
}

}  // namespace
}  // namespace hitf::pipeline
