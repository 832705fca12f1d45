// The temporal vote and the matcher, backend-independent.
#include <cmath>

#include <gtest/gtest.h>

#include "identity/identity.h"

namespace hitf::identity {
namespace {

FrameIdentity Said(std::optional<std::string> user, double confidence = 0.8) {
  FrameIdentity f;
  f.face_found = user.has_value();
  f.user = std::move(user);
  f.confidence = f.user ? confidence : 0.0;
  return f;
}

TEST(TemporalVote, ConfirmsAUserAfterTVotesOfTheWindow) {
  TemporalVote vote;  // W = 10, T = 7
  for (int i = 0; i < 6; ++i) EXPECT_FALSE(vote.Push(Said("alice")).has_value()) << "frame " << i;
  EXPECT_EQ(vote.Push(Said("alice")).value_or(""), "alice");
}

TEST(TemporalVote, SwitchesToANewUserOnlyOnceTheyHoldTVotes) {
  TemporalVote vote;
  for (int i = 0; i < 10; ++i) vote.Push(Said("alice"));
  ASSERT_EQ(vote.active_user().value_or(""), "alice");
  int frames = 0;
  while (vote.active_user().value_or("") != "bob" && frames < 20) {
    vote.Push(Said("bob"));
    ++frames;
  }
  EXPECT_EQ(frames, 7) << "a clean switch needs exactly T frames of the newcomer";
}

TEST(TemporalVote, AFlickeringFrameDoesNotChangeTheActiveUser) {
  TemporalVote vote;
  for (int i = 0; i < 10; ++i) vote.Push(Said("alice"));
  for (int i = 0; i < 30; ++i) {
    // every third frame names someone else, or nobody
    const auto& active = vote.Push(i % 3 == 0 ? Said(i % 2 ? std::optional<std::string>("bob") : std::nullopt) : Said("alice"));
    EXPECT_EQ(active.value_or(""), "alice") << "frame " << i;
  }
}

TEST(TemporalVote, AnImpostorWhoseFramesMatchNobodyEndsTheActiveUser) {
  TemporalVote vote;
  for (int i = 0; i < 10; ++i) vote.Push(Said("alice"));
  // a stranger sits down: no frame matches an enrolled user
  for (int i = 0; i < 6; ++i) EXPECT_EQ(vote.Push(Said(std::nullopt)).value_or(""), "alice");
  EXPECT_FALSE(vote.Push(Said(std::nullopt)).has_value()) << "T unknown frames make the active user unknown";
}

TEST(TemporalVote, AnOcclusionShorterThanTFramesKeepsTheUser) {
  TemporalVote vote;
  for (int i = 0; i < 10; ++i) vote.Push(Said("alice"));
  for (int i = 0; i < 5; ++i) EXPECT_EQ(vote.Push(FrameIdentity{}).value_or(""), "alice");  // no face found
  for (int i = 0; i < 10; ++i) EXPECT_EQ(vote.Push(Said("alice")).value_or(""), "alice");
}

TEST(TemporalVote, LowConfidenceVotesDoNotConfirm) {
  TemporalVote vote({10, 7, 0.3});
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(vote.Push(Said("alice", 0.1)).has_value());
  for (int i = 0; i < 10; ++i) vote.Push(Said("alice", 0.6));
  EXPECT_EQ(vote.active_user().value_or(""), "alice");
}

TEST(TemporalVote, RejectsAThresholdOutsideTheWindow) {
  EXPECT_THROW(TemporalVote({10, 11, 0.1}), InputError);
  EXPECT_THROW(TemporalVote({0, 0, 0.1}), InputError);
  EXPECT_NO_THROW(TemporalVote({1, 1, 0.0}));
}

TEST(Matcher, MetricsAndConfidence) {
  const std::vector<float> a = {3, 4}, b = {6, 8}, c = {-4, 3};
  EXPECT_NEAR(CompareEmbeddings(Metric::kCosine, a, b), 1.0, 1e-9);
  EXPECT_NEAR(CompareEmbeddings(Metric::kCosine, a, c), 0.0, 1e-9);
  EXPECT_NEAR(CompareEmbeddings(Metric::kEuclidean, a, b), 5.0, 1e-9);
  EXPECT_NEAR(CompareEmbeddings(Metric::kEuclideanL2, a, b), 0.0, 1e-6);
  EXPECT_NEAR(CompareEmbeddings(Metric::kEuclideanL2, a, c), std::sqrt(2.0), 1e-9);
  const MatchOptions cosine{Metric::kCosine, 0.5}, raw{Metric::kEuclidean, 10.734};
  EXPECT_TRUE(IsMatch(cosine, 0.6));
  EXPECT_FALSE(IsMatch(cosine, 0.4));
  EXPECT_TRUE(IsMatch(raw, 10.0));
  EXPECT_FALSE(IsMatch(raw, 11.0));
  EXPECT_DOUBLE_EQ(MatchConfidence(cosine, 0.4), 0.0);
  EXPECT_NEAR(MatchConfidence(cosine, 0.75), 0.5, 1e-9);
  EXPECT_DOUBLE_EQ(MatchConfidence(cosine, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(MatchConfidence(raw, 0.0), 1.0);
  EXPECT_THROW(CompareEmbeddings(Metric::kCosine, a, {1, 2, 3}), std::invalid_argument);
  EXPECT_EQ(ParseMetric("euclidean"), Metric::kEuclidean);
  EXPECT_THROW(ParseMetric("manhattan"), InputError);
}

// an identifier whose "embedder" answers the vector it is handed (the matcher alone under test)
class GivenEmbedding : public Identifier {
 public:
  explicit GivenEmbedding(const IdentitySetup& setup) : Identifier(MatchOptions{Metric::kCosine, 0.5}, setup) {}
  std::string_view name() const override { return "given"; }
  std::string model_id() const override { return "given"; }
  size_t embedding_size() const override { return 2; }
  std::optional<FaceEmbedding> Embed(const FaceFrame&) override { return FaceEmbedding{{}, next}; }
  std::vector<float> next;
};

TEST(Identifier, AMarginOverTheSecondNearestLeavesAnAmbiguousFaceUnnamed) {
  // ann at 0 degrees, bea at 20: a face at 8 degrees is close to both (cosine 0.990 and 0.978)
  auto at = [](double deg) { return std::vector<float>{float(std::cos(deg * M_PI / 180)), float(std::sin(deg * M_PI / 180))}; };
  for (double margin : {0.0, 0.05}) {
    IdentitySetup setup;
    setup.margin = margin;
    GivenEmbedding id(setup);
    id.SetGallery({{"ann", {at(0)}}, {"bea", {at(20)}}});
    id.next = at(8);
    const FrameIdentity between = id.Identify({});
    EXPECT_EQ(between.nearest_user, "ann");
    EXPECT_EQ(between.user.has_value(), margin == 0.0) << "margin " << margin;
    id.next = at(-5);  // ann at 0.996, bea at 0.906: clear of the margin
    EXPECT_EQ(id.Identify({}).user.value_or(""), "ann") << "margin " << margin;
  }
  IdentitySetup negative;
  negative.margin = -0.1;
  EXPECT_THROW(GivenEmbedding{negative}, InputError);
}

TEST(Identifier, OracleAnswersItsTruthAtOnce) {
  std::optional<std::string> seated = "carol";
  IdentitySetup setup;
  setup.truth = [&] { return seated; };
  auto oracle = MakeIdentifier("oracle", setup);
  EXPECT_EQ(oracle->Observe({}).value_or(""), "carol");
  seated.reset();
  EXPECT_FALSE(oracle->Observe({}).has_value());
  EXPECT_FALSE(oracle->Embed({}).has_value()) << "the oracle needs no templates";
}

TEST(Identifier, FactoryNamesTheBackends) {
  EXPECT_EQ(IdentifierBackendNames(), (std::vector<std::string>{"embedded", "sface", "oracle"}));
  EXPECT_EQ(DefaultIdentityBackend(), "embedded");
  try {
    MakeIdentifier("retina");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("embedded, sface, oracle"), std::string::npos) << e.what();
  }
  IdentitySetup missing;
  missing.models_dir = "/nonexistent/identity-models";
  try {
    MakeIdentifier("embedded", missing);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/identity-models"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hitf::identity
