// The embedded reasoner's steps one at a time (internal/embedded.h): evidence, counts, family
// reliability, scores, choice, neighbour and explanation; and the one lexicon every caller shares.
#include <cstdlib>
#include <filesystem>
#include <unistd.h>

#include <gtest/gtest.h>

#include "common/common.h"
#include "reasoning/internal/embedded.h"
#include "reasoning/internal/lexicon.h"

namespace hitf::reasoning::internal {
namespace {

ObjectView Seen(const std::string& name, const std::string& color, const std::string& location) {
  return {name, {{"color", color}}, location};
}

class EmbeddedSteps : public ::testing::Test {
 protected:
  EmbeddedSteps() : space_(Lexicon::Open(), ModifierVocabulary::Load()) {}
  size_t At(const Evidence& e, const std::string& location) {
    return size_t(std::find(e.locations.begin(), e.locations.end(), location) - e.locations.begin());
  }
  // kinds mixed across locations, colours not: red things at A, blue things at B
  PlacementQuery ByColor() {
    PlacementQuery q;
    q.history = {Seen("pen", "red", "A"),  Seen("mug", "red", "A"),  Seen("book", "red", "A"),
                 Seen("pencil", "blue", "B"), Seen("cup", "blue", "B"), Seen("notebook", "blue", "B")};
    return q;
  }
  // colours mixed, kinds not: writing tools at A, drinkware at B
  PlacementQuery ByKind() {
    PlacementQuery q;
    q.history = {Seen("pen", "red", "A"), Seen("pencil", "blue", "A"), Seen("marker", "green", "A"),
                 Seen("mug", "blue", "B"), Seen("cup", "green", "B"), Seen("glass", "red", "B")};
    return q;
  }
  struct Run {
    Evidence evidence;
    FeatureCounts counts;
    FamilyReliability reliability;
  };
  Run Analyse(const PlacementQuery& q, const ObjectView& new_object) {
    space_.Of(new_object.name, new_object.tags);
    Run r{GatherEvidence(q, &q.history, space_), {}, {}};
    r.counts = CountFeatures(r.evidence);
    r.reliability = EstimateReliability(r.evidence, r.counts, space_);
    return r;
  }
  FeatureSpace space_;
};

TEST_F(EmbeddedSteps, EvidenceIsTheHistoryAtItsUsualPlaceThenTheDeskItDoesNotKnow) {
  PlacementQuery q;
  q.history = {{"mug", {{"color", "red"}, {"category", "drinkware"}}, "A"},
               {"mug", {{"color", "red"}}, "A"},
               {"mug", {{"color", "red"}}, "C"},
               {"pen", {}, "B"}};
  q.current_objects = {{"mug", {{"color", "red"}}, "E"},  // known to the history: it stays at A
                       {"lamp", {}, "F"}};               // unknown: counts where it is
  q.candidates = {"A", "B", "C", "D", "E", "F"};
  const Evidence e = GatherEvidence(q, &q.history, space_);
  ASSERT_EQ(e.objects.size(), 3u);
  EXPECT_EQ(e.objects[0].name, "mug");
  EXPECT_EQ(e.locations[e.objects[0].home], "A");
  EXPECT_EQ(e.objects[0].tags.count("category"), 0u) << "only the attribute head's tags are evidence";
  EXPECT_TRUE(e.objects[0].from_history);
  EXPECT_EQ(e.objects[2].name, "lamp");
  EXPECT_EQ(e.locations[e.objects[2].home], "F");
  EXPECT_FALSE(e.objects[2].from_history);
  EXPECT_EQ(e.evidence_locations, 3u);  // A, B, F
  EXPECT_EQ(e.locations.size(), 6u);    // then the candidates C, D, E
  // prior: (objects there + 1) / (objects + locations)
  EXPECT_DOUBLE_EQ(e.prior[At(e, "A")], 2.0 / 9.0);
  EXPECT_DOUBLE_EQ(e.prior[At(e, "D")], 1.0 / 9.0);
  // without the history (S1, S2) the desk is all there is
  const Evidence desk = GatherEvidence(q, nullptr, space_);
  ASSERT_EQ(desk.objects.size(), 2u);
  EXPECT_EQ(desk.locations[desk.objects[0].home], "E");
}

TEST_F(EmbeddedSteps, SensesAreThoseThatFitTheScene) {
  // "mouse": WordNet's first sense is the animal, a later one the computer's device
  const std::vector<int>& mouse = space_.SenseDomains("mouse");
  const std::vector<int>& keyboard = space_.SenseDomains("keyboard");
  const std::vector<int>& cat = space_.SenseDomains("cat");
  ASSERT_GE(mouse.size(), 4u);
  DomainCounts desk{}, pets{};
  for (const char* o : {"keyboard", "monitor", "stapler"}) CountDomains(space_.SenseDomains(o), +1, desk);
  for (const char* o : {"cat", "dog", "hamster"}) CountDomains(space_.SenseDomains(o), +1, pets);
  const SenseMask at_desk = FittingSenses(mouse, desk), with_pets = FittingSenses(mouse, pets);
  EXPECT_FALSE(at_desk & 1) << "on a desk a mouse is not the animal";
  EXPECT_TRUE(with_pets & 1) << "among pets it is";
  bool device = false;
  for (size_t i = 0; i < mouse.size(); ++i) device = device || ((at_desk >> i & 1) && mouse[i] == keyboard[0]);
  EXPECT_TRUE(device) << "the device sense fits the desk";
  EXPECT_EQ(FittingSenses(mouse, DomainCounts{}), kAllSenses) << "an empty scene keeps every sense";
  // an object's own vote, left out, leaves nothing to fit; added and removed, it leaves nothing
  DomainCounts one{};
  CountDomains(cat, +1, one);
  EXPECT_EQ(FittingSenses(cat, one, true), kAllSenses);
  const SenseMask beside_cat = FittingSenses(mouse, one);
  EXPECT_TRUE(beside_cat & 1) << "beside a cat, a mouse is the animal";
  EXPECT_NE(beside_cat, kAllSenses) << "and not every sense fits";
  CountDomains(cat, -1, one);
  for (double n : one) EXPECT_NEAR(n, 0, 1e-12);
  // the features follow the senses kept: the animal's hypernyms only among pets
  const ObjectFeatures& all = space_.Of("mouse", {}), &fitted = space_.Of("mouse", {}, at_desk);
  EXPECT_LT(fitted.features.size(), all.features.size());
  EXPECT_EQ(fitted.features.front(), all.features.front()) << "the identity feature is the same";
}

TEST_F(EmbeddedSteps, CountsAreObjectsPerFeatureAndLocation) {
  const PlacementQuery q = ByColor();
  const Evidence e = GatherEvidence(q, &q.history, space_);
  const FeatureCounts c = CountFeatures(e);
  ASSERT_EQ(c.slots.size(), 6u);
  // "red" is the colour feature the first three objects share
  const ObjectFeatures& pen = *e.objects[0].features;
  const uint32_t color = space_.Family("color");
  size_t red = pen.features.size();
  for (size_t j = 0; j < pen.features.size(); ++j) {
    if (FeatureSpace::FamilyOf(pen.features[j]) == color) red = j;
  }
  ASSERT_LT(red, pen.features.size());
  const uint32_t slot = c.slots[0][red];
  EXPECT_EQ(c.total[slot], 3);
  EXPECT_EQ(c.at[slot * c.locations + At(e, "A")], 3);
  EXPECT_EQ(c.at[slot * c.locations + At(e, "B")], 0);
}

TEST_F(EmbeddedSteps, LeavingOneOutFindsTheFamilyTheUserArrangesBy) {
  const ObjectView crayon{"crayon", {{"color", "red"}}, ""};
  const Run by_color = Analyse(ByColor(), crayon);
  const Run by_kind = Analyse(ByKind(), crayon);
  const uint32_t color = space_.Family("color"), semantic = space_.Family("semantic");
  EXPECT_GT(by_color.reliability.reliability[color], by_color.reliability.reliability[semantic]);
  EXPECT_GT(by_kind.reliability.reliability[semantic], by_kind.reliability.reliability[color]);
  EXPECT_DOUBLE_EQ(by_color.reliability.credit[color], by_color.reliability.evaluated[color]) << "colour predicts every object";
  EXPECT_LT(by_kind.reliability.credit[color], by_kind.reliability.evaluated[color]) << "colour mispredicts some kinds";
}

TEST_F(EmbeddedSteps, HeldOutSupportDoesNotCountTheObjectItself) {
  const PlacementQuery q = ByColor();
  const Evidence e = GatherEvidence(q, &q.history, space_);
  const FeatureCounts c = CountFeatures(e);
  const ObjectFeatures& pen = *e.objects[0].features;
  const uint32_t identity = space_.identity();
  // the pen's identity feature is its own alone: held out, nothing is left to share it
  size_t end = 0;
  while (end < pen.features.size() && FeatureSpace::FamilyOf(pen.features[end]) == identity) ++end;
  std::vector<double> support;
  std::vector<Feature> carrier;
  EXPECT_FALSE(FamilySupport(pen, 0, end, &c.slots[0], e.objects[0].home, c, e.prior, Vote::kBest, space_, support, carrier));
  EXPECT_TRUE(FamilySupport(pen, 0, end, nullptr, std::nullopt, c, e.prior, Vote::kBest, space_, support, carrier));
  EXPECT_GT(support[At(e, "A")], e.prior[At(e, "A")]);
  EXPECT_EQ(carrier[At(e, "A")], pen.features[0]);
  EXPECT_EQ(carrier[At(e, "B")], 0u);
}

TEST_F(EmbeddedSteps, ScoresFollowTheReliableFamilyAndTheChoiceKeepsToTheCandidates) {
  const ObjectView crayon{"crayon", {{"color", "blue"}}, ""};
  const PlacementQuery q = ByColor();
  const Run r = Analyse(q, crayon);
  const ObjectFeatures& f = space_.Of(crayon.name, crayon.tags);
  const LocationScores s = ScoreLocations(f, r.evidence, r.counts, r.reliability, space_);
  const size_t a = At(r.evidence, "A"), b = At(r.evidence, "B");
  EXPECT_GT(s.score[b], s.score[a]) << "a blue crayon goes with the blue things";
  EXPECT_EQ(DecidingFamily(s, r.reliability, b), space_.Family("color"));
  EXPECT_EQ(ChooseLocation(s, r.evidence, {}).location, b);
  EXPECT_EQ(ChooseLocation(s, r.evidence, {"A"}).location, a) << "only a candidate may be chosen";
  // a candidate nothing is known about cannot be chosen alone
  PlacementQuery with_empty = q;
  with_empty.candidates = {"Z"};
  const Run z = Analyse(with_empty, crayon);
  const LocationScores sz = ScoreLocations(f, z.evidence, z.counts, z.reliability, space_);
  const Choice none = ChooseLocation(sz, z.evidence, {"Z"});
  EXPECT_FALSE(none.location);
  EXPECT_NE(none.error.find("no evidence"), std::string::npos);
}

TEST_F(EmbeddedSteps, TheNeighbourAndTheExplanationNameWhatDecided) {
  const ObjectView crayon{"crayon", {{"color", "blue"}}, ""};
  const PlacementQuery q = ByColor();
  const Run r = Analyse(q, crayon);
  const ObjectFeatures& f = space_.Of(crayon.name, crayon.tags);
  const LocationScores s = ScoreLocations(f, r.evidence, r.counts, r.reliability, space_);
  const size_t b = At(r.evidence, "B");
  const uint32_t deciding = DecidingFamily(s, r.reliability, b);
  // anchors on the desk win over evidence objects; only those at the chosen location count
  const std::vector<ObjectView> desk = {{"stapler", {{"color", "blue"}}, "B"}, {"pencil", {{"color", "blue"}}, "A"}};
  EXPECT_EQ(ChooseNeighbour(f, b, s.carrier[deciding][b], desk, r.evidence, r.reliability, space_), "stapler");
  // with no anchors: the evidence object there most like it (the pencil: colour and kind)
  EXPECT_EQ(ChooseNeighbour(f, b, s.carrier[deciding][b], {}, r.evidence, r.reliability, space_), "pencil");
  const Explanation x = Explain("crayon", b, "pencil", r.evidence, s, r.reliability, space_);
  EXPECT_NE(x.analysis.find("6 placed objects over 2 locations"), std::string::npos) << x.analysis;
  EXPECT_NE(x.analysis.find("best explained by color"), std::string::npos) << x.analysis;
  EXPECT_NE(x.rationale.find("goes to B because both have color blue with the pencil"), std::string::npos) << x.rationale;
}

// every policy of a process (made afresh per run) shares one lexicon and what it has looked up;
// a folder without WordNet is still refused, naming it
TEST(Lexicon, EveryCallerSharesOneLexiconAndAMissingDatabaseIsRefused) {
  const auto first = Lexicon::Open(), second = Lexicon::Open();
  ASSERT_EQ(first.get(), second.get());
  const LexicalEntry& mug = first->Lookup("red mug");
  EXPECT_EQ(mug.lemma, "mug");
  EXPECT_EQ(mug.modifiers, std::vector<std::string>{"red"});
  EXPECT_EQ(&second->Lookup("red mug"), &mug);

  const auto empty = std::filesystem::temp_directory_path() / ("hitf_no_wordnet_" + std::to_string(getpid()));
  std::filesystem::create_directories(empty);
  const char* before = std::getenv("WNSEARCHDIR");
  const std::string saved = before ? before : "";
  setenv("WNSEARCHDIR", empty.c_str(), 1);
  try {
    Lexicon::Open();
    ADD_FAILURE() << "a folder without data.noun was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(empty.string()), std::string::npos) << e.what();
  }
  if (before) setenv("WNSEARCHDIR", saved.c_str(), 1);
  else unsetenv("WNSEARCHDIR");
  std::filesystem::remove_all(empty);
  EXPECT_EQ(Lexicon::Open().get(), first.get());
}

}  // namespace
}  // namespace hitf::reasoning::internal
