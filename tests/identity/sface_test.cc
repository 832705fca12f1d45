// The sface identity backend (YuNet + SFace through OpenCV's FaceDetectorYN and FaceRecognizerSF)
// on the tiny fixtures in tests/data/identity (made by
// tests/identity/onnx_fixtures/make_sface_fixtures.py, whose docstring says what each gives): the
// fixture detector finds a face where a frame has a white 32x32 square on the 32-pixel grid, its
// box the 96x96 square around it; the fixture recognizer's feature follows the crop's colours.
#include <unistd.h>

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "common/common.h"
#include "identity/identity.h"

#include "tests/test_files.h"

namespace hitf::identity {
namespace {

namespace fs = std::filesystem;

const fs::path kFixtures = testing_files::SourceRoot() / "tests" / "data" / "identity";
const fs::path kYunet = kFixtures / "tiny_yunet.onnx";
const fs::path kSface = kFixtures / "tiny_sface.onnx";

std::filesystem::path TempDir() { return testing_files::TestTempDir("sface"); }

using testing_files::WriteTestFile;

// A `size` frame (RGB) of one background colour with white 32x32 squares at these top-left corners.
cv::Mat Frame(cv::Scalar background_rgb, std::vector<cv::Point> squares = {{128, 96}}, cv::Size size = {320, 240},
              cv::Scalar square_rgb = cv::Scalar::all(255)) {
  cv::Mat rgb(size, CV_8UC3, background_rgb);
  for (const auto& p : squares) rgb(cv::Rect(p.x, p.y, 32, 32)).setTo(square_rgb);
  return rgb;
}

FaceFrame Face(const cv::Mat& rgb) { return FaceFrame{rgb, 0.0}; }

const cv::Scalar kRed(200, 40, 40), kBlue(40, 40, 200), kGreen(40, 200, 40);

IdentitySetup FixtureSetup() {
  IdentitySetup setup;
  setup.sface.detector = kYunet;
  setup.sface.recognizer = kSface;
  return setup;
}

void ExpectBox(const std::array<double, 4>& box, double u0, double v0, double u1, double v1) {
  EXPECT_NEAR(box[0], u0, 1e-3);
  EXPECT_NEAR(box[1], v0, 1e-3);
  EXPECT_NEAR(box[2], u1, 1e-3);
  EXPECT_NEAR(box[3], v1, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// The fixtures, straight through OpenCV

TEST(SfaceFixtures, OpenCvsFaceDetectorFindsTheDescribedFace) {
  ASSERT_TRUE(fs::is_regular_file(kYunet)) << kYunet;
  // the outputs FaceDetectorYN (OpenCV 4.6) reads: one row per prior (4385 at 320x240)
  cv::dnn::Net net = cv::dnn::readNetFromONNX(kYunet.string());
  const int dims[4] = {1, 3, 240, 320};
  net.setInput(cv::Mat(4, dims, CV_32F, cv::Scalar(0)));
  std::vector<cv::Mat> outs;
  net.forward(outs, std::vector<cv::String>{"loc", "conf", "iou"});
  ASSERT_EQ(outs.size(), 3u);
  EXPECT_EQ(outs[0].total(), 4385u * 14);
  EXPECT_EQ(outs[1].total(), 4385u * 2);
  EXPECT_EQ(outs[2].total(), 4385u);

  auto detector = cv::FaceDetectorYN::create(kYunet.string(), "", cv::Size(320, 240), 0.9f, 0.3f, 50);
  cv::Mat bgr, faces;
  cv::cvtColor(Frame(kRed), bgr, cv::COLOR_RGB2BGR);
  detector->detect(bgr, faces);
  ASSERT_EQ(faces.rows, 1);
  ASSERT_EQ(faces.cols, 15);
  EXPECT_NEAR(faces.at<float>(0, 0), 96, 1e-3);  // x, y, w, h
  EXPECT_NEAR(faces.at<float>(0, 1), 64, 1e-3);
  EXPECT_NEAR(faces.at<float>(0, 2), 96, 1e-3);
  EXPECT_NEAR(faces.at<float>(0, 3), 96, 1e-3);
  EXPECT_NEAR(faces.at<float>(0, 14), 0.95, 1e-4);
  EXPECT_LT(faces.at<float>(0, 4), faces.at<float>(0, 6));  // the right eye left of the left eye in the image

  // a (240, 240, 240) square scores ~0.81: under the 0.9 threshold; a black frame has no face
  cv::cvtColor(Frame(kRed, {{128, 96}}, {320, 240}, cv::Scalar::all(240)), bgr, cv::COLOR_RGB2BGR);
  detector->detect(bgr, faces);
  EXPECT_EQ(faces.rows, 0);
  detector->detect(cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(0)), faces);
  EXPECT_EQ(faces.rows, 0);
}

TEST(SfaceFixtures, OpenCvsFaceRecognizerGives128NumbersThatFollowTheColour) {
  ASSERT_TRUE(fs::is_regular_file(kSface)) << kSface;
  auto recognizer = cv::FaceRecognizerSF::create(kSface.string(), "");
  cv::Mat a, b;
  recognizer->feature(cv::Mat(112, 112, CV_8UC3, cv::Scalar(40, 40, 200)), a);  // BGR: red
  a = a.clone();  // OpenCV 4.6 hands back its network's output buffer, which the next call overwrites
  recognizer->feature(cv::Mat(112, 112, CV_8UC3, cv::Scalar(200, 40, 40)), b);  // blue
  ASSERT_EQ(a.type(), CV_32F);
  EXPECT_EQ(a.rows, 1);
  EXPECT_EQ(a.cols, 128);
  EXPECT_GT(cv::norm(a, b), 50);
}

// ---------------------------------------------------------------------------------------------
// The backend

TEST(SfaceIdentifier, BuildsWithOpenCvsDefaultsAndAModelId) {
  const auto identifier = MakeIdentifier("sface", FixtureSetup());
  EXPECT_EQ(identifier->name(), "sface");
  EXPECT_EQ(identifier->match().metric, Metric::kCosine);
  EXPECT_DOUBLE_EQ(identifier->match().threshold, 0.363);
  const std::string id = identifier->model_id();
  const std::string prefix = "sface:tiny_sface.onnx:";
  ASSERT_EQ(id.rfind(prefix, 0), 0u) << id;
  const std::string hash = id.substr(prefix.size());
  EXPECT_EQ(hash.size(), 12u) << id;
  EXPECT_EQ(hash.find_first_not_of("0123456789abcdef"), std::string::npos) << id;
  // the same bytes under another name: the same hash; the id is deterministic
  EXPECT_EQ(MakeIdentifier("sface", FixtureSetup())->model_id(), id);
  const auto dir = TempDir();
  IdentitySetup copy = FixtureSetup();
  copy.sface.recognizer = dir / "other.onnx";
  fs::copy_file(kSface, copy.sface.recognizer);
  EXPECT_EQ(MakeIdentifier("sface", copy)->model_id(), "sface:other.onnx:" + hash);
  fs::remove_all(dir);
}

TEST(SfaceIdentifier, EmbedFindsTheFaceAndGivesA128DRawFeature) {
  const auto identifier = MakeIdentifier("sface", FixtureSetup());
  const auto e = identifier->Embed(Face(Frame(kRed)));
  ASSERT_TRUE(e.has_value());
  ExpectBox(e->face.box_px, 96, 64, 192, 160);
  EXPECT_NEAR(e->face.score, 0.95, 1e-4);
  ASSERT_EQ(e->vector.size(), 128u);
  double norm = 0;
  for (float x : e->vector) norm += double(x) * x;
  EXPECT_GT(std::sqrt(norm), 2.0);  // raw, not unit-normalized

  // the same frame again: the same feature
  EXPECT_EQ(identifier->Embed(Face(Frame(kRed)))->vector, e->vector);
  // no square, no face
  EXPECT_FALSE(identifier->Embed(Face(Frame(kRed, {}))).has_value());
  EXPECT_FALSE(identifier->Embed(Face(cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(0)))).has_value());
  // two faces: the surer one (a white square, 0.95, over a (252, 252, 252) one, ~0.924)
  cv::Mat two = Frame(kRed, {{128, 96}});
  two(cv::Rect(256, 160, 32, 32)).setTo(cv::Scalar::all(252));
  const auto best = identifier->Embed(Face(two));
  ASSERT_TRUE(best.has_value());
  ExpectBox(best->face.box_px, 96, 64, 192, 160);
  EXPECT_NEAR(best->face.score, 0.95, 1e-4);
}

TEST(SfaceIdentifier, FollowsTheFrameSizeAndClipsTheBox) {
  const auto identifier = MakeIdentifier("sface", FixtureSetup());
  ASSERT_TRUE(identifier->Embed(Face(Frame(kRed))).has_value());
  // a larger frame (a new input size for the detector), the face in a corner: the box is clipped
  const auto e = identifier->Embed(Face(Frame(kBlue, {{0, 0}}, {640, 480})));
  ASSERT_TRUE(e.has_value());
  ExpectBox(e->face.box_px, 0, 0, 64, 64);  // the 96x96 box centred on (16, 16): x, y -32..64
  EXPECT_EQ(e->vector.size(), 128u);
  // an odd size
  const auto odd = identifier->Embed(Face(Frame(kBlue, {{64, 32}}, {333, 250})));
  ASSERT_TRUE(odd.has_value());
  ExpectBox(odd->face.box_px, 32, 0, 128, 96);
  // and back
  const auto back = identifier->Embed(Face(Frame(kRed)));
  ASSERT_TRUE(back.has_value());
  ExpectBox(back->face.box_px, 96, 64, 192, 160);
}

TEST(SfaceIdentifier, CropsOfDifferentColoursGiveDifferentFeatures) {
  const auto identifier = MakeIdentifier("sface", FixtureSetup());
  const auto red = identifier->Embed(Face(Frame(kRed)));
  const auto blue = identifier->Embed(Face(Frame(kBlue)));
  ASSERT_TRUE(red && blue);
  EXPECT_NE(red->vector, blue->vector);
  EXPECT_LT(CompareEmbeddings(Metric::kCosine, red->vector, blue->vector), 0.363);
  EXPECT_GT(CompareEmbeddings(Metric::kEuclidean, red->vector, blue->vector), 10.734);
}

TEST(SfaceIdentifier, IdentifiesAnEnrolledUserByCosine) {
  const auto identifier = MakeIdentifier("sface", FixtureSetup());
  const auto alice = identifier->Embed(Face(Frame(kRed)));
  const auto bob = identifier->Embed(Face(Frame(kBlue)));
  ASSERT_TRUE(alice && bob);
  identifier->SetGallery({{"alice", {alice->vector}}, {"bob", {bob->vector}}});

  const FrameIdentity a = identifier->Identify(Face(Frame(kRed)));
  EXPECT_TRUE(a.face_found);
  ASSERT_TRUE(a.user.has_value());
  EXPECT_EQ(*a.user, "alice");
  EXPECT_EQ(a.nearest_user, "alice");
  EXPECT_NEAR(a.distance, 1.0, 1e-5);
  EXPECT_GT(a.confidence, 0.0);
  EXPECT_LE(a.confidence, 1.0);
  ExpectBox(a.face.box_px, 96, 64, 192, 160);
  EXPECT_GE(a.elapsed_ms, 0.0);

  const FrameIdentity b = identifier->Identify(Face(Frame(kBlue)));
  ASSERT_TRUE(b.user.has_value());
  EXPECT_EQ(*b.user, "bob");

  // nobody there
  const FrameIdentity empty = identifier->Identify(Face(Frame(kRed, {})));
  EXPECT_FALSE(empty.face_found);
  EXPECT_FALSE(empty.user.has_value());

  // someone not enrolled: bob's template alone, alice's face (cosine ~-0.5, under 0.363)
  identifier->SetGallery({{"bob", {bob->vector}}});
  const FrameIdentity stranger = identifier->Identify(Face(Frame(kRed)));
  EXPECT_TRUE(stranger.face_found);
  EXPECT_FALSE(stranger.user.has_value());
  EXPECT_EQ(stranger.nearest_user, "bob");
  EXPECT_DOUBLE_EQ(stranger.confidence, 0.0);
}

TEST(SfaceIdentifier, ThePapersEuclideanRuleThroughTheSetup) {
  IdentitySetup setup = FixtureSetup();
  setup.match = MatchOptions{Metric::kEuclidean, 10.734};
  const auto identifier = MakeIdentifier("sface", setup);
  EXPECT_EQ(identifier->match().metric, Metric::kEuclidean);
  EXPECT_DOUBLE_EQ(identifier->match().threshold, 10.734);
  const auto alice = identifier->Embed(Face(Frame(kRed)));
  const auto bob = identifier->Embed(Face(Frame(kBlue)));
  ASSERT_TRUE(alice && bob);
  identifier->SetGallery({{"alice", {alice->vector}}, {"bob", {bob->vector}}});

  const FrameIdentity a = identifier->Identify(Face(Frame(kRed)));
  ASSERT_TRUE(a.user.has_value());
  EXPECT_EQ(*a.user, "alice");
  EXPECT_NEAR(a.distance, 0.0, 1e-4);  // the raw features: the same frame, the same numbers
  EXPECT_GT(a.confidence, 0.0);
  EXPECT_LE(a.confidence, 1.0);

  // a green background: ~100 from both, far past tau
  const FrameIdentity stranger = identifier->Identify(Face(Frame(kGreen)));
  EXPECT_TRUE(stranger.face_found);
  EXPECT_FALSE(stranger.user.has_value());
  EXPECT_GT(stranger.distance, 10.734);
  EXPECT_DOUBLE_EQ(stranger.confidence, 0.0);
}

TEST(SfaceIdentifier, TheVoteConfirmsTheUser) {
  IdentitySetup setup = FixtureSetup();
  setup.vote = VoteOptions{3, 2, 0.1};
  const auto identifier = MakeIdentifier("sface", setup);
  const auto alice = identifier->Embed(Face(Frame(kRed)));
  ASSERT_TRUE(alice.has_value());
  identifier->SetGallery({{"alice", {alice->vector}}});
  EXPECT_FALSE(identifier->Observe(Face(Frame(kRed))).has_value());  // one vote of the two needed
  const auto confirmed = identifier->Observe(Face(Frame(kRed)));
  ASSERT_TRUE(confirmed.has_value());
  EXPECT_EQ(*confirmed, "alice");
  EXPECT_EQ(identifier->last_frame().user, std::optional<std::string>("alice"));
}

TEST(SfaceIdentifier, RejectsFramesItCannotRead) {
  const auto identifier = MakeIdentifier("sface", FixtureSetup());
  cv::Mat grey;
  cv::cvtColor(Frame(kRed), grey, cv::COLOR_RGB2GRAY);
  EXPECT_THROW(identifier->Embed(Face(grey)), std::invalid_argument);
  EXPECT_THROW(identifier->Embed(Face(cv::Mat())), std::invalid_argument);
  EXPECT_THROW(identifier->Embed(Face(cv::Mat(32, 32, CV_8UC3, cv::Scalar::all(0)))), std::invalid_argument);
}

// The InputError of building the backend from `setup`; fails the test when it builds.
InputError BuildError(const IdentitySetup& setup) {
  try {
    MakeIdentifier("sface", setup);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "the sface backend was built";
  return InputError("", "", "");
}

// Checks that `e` names `file` and `option`, in its fields and its one-line message.
void ExpectNames(const InputError& e, const fs::path& file, const std::string& option) {
  EXPECT_EQ(e.file(), file.string());
  EXPECT_EQ(e.field(), option);
  const std::string what = e.what();
  EXPECT_NE(what.find(file.string()), std::string::npos) << what;
  EXPECT_NE(what.find(option), std::string::npos) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << what;
}

TEST(SfaceIdentifier, MissingEmptyOrMalformedFilesAreInputErrorsNamingThem) {
  const auto dir = TempDir();
  const fs::path missing = dir / "no_such.onnx";
  const fs::path empty = WriteTestFile(dir / "empty.onnx", "");
  const fs::path garbage = WriteTestFile(dir / "garbage.onnx", "this is not an ONNX model\n");
  for (const char* option : {"--yunet", "--sface"}) {
    SCOPED_TRACE(option);
    const bool detector = std::string(option) == "--yunet";
    const auto with = [&](const fs::path& path) {
      IdentitySetup setup = FixtureSetup();
      (detector ? setup.sface.detector : setup.sface.recognizer) = path;
      return setup;
    };
    InputError e = BuildError(with(missing));
    ExpectNames(e, missing, option);
    EXPECT_NE(e.reason().find("no such file"), std::string::npos) << e.what();

    e = BuildError(with(empty));
    ExpectNames(e, empty, option);
    EXPECT_NE(e.reason().find("empty"), std::string::npos) << e.what();

    e = BuildError(with(garbage));
    ExpectNames(e, garbage, option);
    EXPECT_NE(e.reason().find("OpenCV cannot load it"), std::string::npos) << e.what();

    e = BuildError(with(dir));
    ExpectNames(e, dir, option);

    // no file given: the error names the option
    e = BuildError(with(fs::path()));
    EXPECT_EQ(e.file(), option);
  }
  fs::remove_all(dir);
}

TEST(SfaceIdentifier, ModelsOfTheWrongKindAreInputErrorsNamingThem) {
  // the recognizer as the detector: no loc / conf / iou outputs
  IdentitySetup setup = FixtureSetup();
  setup.sface.detector = kSface;
  InputError e = BuildError(setup);
  ExpectNames(e, kSface, "--yunet");
  EXPECT_NE(e.reason().find("loc"), std::string::npos) << e.what();
  // the detector as the recognizer: its output is no 1x128 feature
  setup = FixtureSetup();
  setup.sface.recognizer = kYunet;
  e = BuildError(setup);
  ExpectNames(e, kYunet, "--sface");
  EXPECT_NE(e.reason().find("1x128"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace hitf::identity
