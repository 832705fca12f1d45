// The arm study: with poses as perceived, the arm is told what one desk look detected (and the
// trials say what that costs); a perception backend that reads ground truth is refused there.
#include <gtest/gtest.h>

#include "common/common.h"
#include "harness/studies/arm_study.h"

namespace hitf::harness {
namespace {

ArmEvalOptions TwoObjects(const std::string& poses) {
  ArmEvalOptions o;
  o.objects = {"book_red_paper", "notebook_blue_paper"};
  o.targets = 2;
  o.clutter = {0};
  o.poses = poses;
  return o;
}

TEST(ArmStudy, PerceivedPosesComeFromADeskLook) {
  const nlohmann::json eval = EvaluateArm(TwoObjects("perceived"));
  EXPECT_EQ(eval["pose_source"], "perceived");
  EXPECT_EQ(eval["perception"], "embedded");
  const auto& clear = eval["by_clutter"]["0"];
  ASSERT_EQ(clear["trials"].get<int>(), 4);
  // a book and a notebook on a clear desk are seen, and the arm places them from what was seen
  EXPECT_FALSE(clear["statuses"].contains("not_seen")) << clear["statuses"].dump();
  EXPECT_GE(clear["placed"].get<int>(), 3) << clear["statuses"].dump();
}

TEST(ArmStudy, TruthPosesAreTheDefault) {
  const nlohmann::json eval = EvaluateArm(TwoObjects("truth"));
  EXPECT_EQ(eval["pose_source"], "ground_truth");
  EXPECT_FALSE(eval.contains("perception"));
  EXPECT_EQ(eval["by_clutter"]["0"]["placed"].get<int>(), 4) << eval["by_clutter"]["0"]["statuses"].dump();
}

TEST(ArmStudy, RefusesUnknownPosesAndAnOraclePerception) {
  EXPECT_THROW(EvaluateArm(TwoObjects("guessed")), InputError);
  ArmEvalOptions oracle = TwoObjects("perceived");
  oracle.perception = "oracle";
  try {
    EvaluateArm(oracle);
    ADD_FAILURE() << "an oracle perception was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ground truth"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hitf::harness
