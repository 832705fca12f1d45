// The backend-independent parts of identity: the matcher, the temporal vote, the face crop and the
// factory table.
#include "identity/identity.h"
#include "common/factory_table.h"
#include "common/enum_table.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "identity/internal/backends.h"

namespace hitf::identity {

constexpr auto kMetricNames =
    MakeEnumTable<Metric>({{Metric::kCosine, "cosine"}, {Metric::kEuclidean, "euclidean"}, {Metric::kEuclideanL2, "euclidean_l2"}});

Metric ParseMetric(std::string_view name, const std::string& field) { return kMetricNames.Parse(name, field, "", "metric"); }

std::string_view MetricName(Metric metric) { return kMetricNames.Name(metric); }

double CompareEmbeddings(Metric metric, const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size()) throw std::invalid_argument("CompareEmbeddings: lengths differ");
  double dot = 0, na = 0, nb = 0, d2 = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    dot += double(a[i]) * b[i];
    na += double(a[i]) * a[i];
    nb += double(b[i]) * b[i];
    d2 += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  }
  const double norms = std::sqrt(na * nb);
  const double cosine = norms > 0 ? dot / norms : 0.0;
  switch (metric) {
    case Metric::kCosine: return cosine;
    case Metric::kEuclidean: return std::sqrt(d2);
    case Metric::kEuclideanL2: return std::sqrt(std::max(0.0, 2.0 - 2.0 * cosine));
  }
  return cosine;
}

bool IsMatch(const MatchOptions& match, double distance) {
  return match.metric == Metric::kCosine ? distance >= match.threshold : distance < match.threshold;
}

double MatchConfidence(const MatchOptions& match, double distance) {
  if (!IsMatch(match, distance)) return 0.0;
  if (match.metric == Metric::kCosine) return std::clamp((distance - match.threshold) / std::max(1e-9, 1.0 - match.threshold), 0.0, 1.0);
  return std::clamp((match.threshold - distance) / std::max(1e-9, match.threshold), 0.0, 1.0);
}

// ---------------------------------------------------------------------------------------------
// TemporalVote

TemporalVote::TemporalVote(VoteOptions options) : options_(options) {
  if (options_.window < 1) throw InputError("--vote-window", "", "must be at least 1");
  if (options_.threshold < 1 || options_.threshold > options_.window) {
    throw InputError("--vote-threshold", "", "must be between 1 and the window (" + std::to_string(options_.window) + ")");
  }
}

const std::optional<std::string>& TemporalVote::Push(const FrameIdentity& frame) {
  window_.push_back(frame);
  while (int(window_.size()) > options_.window) window_.pop_front();
  std::map<std::string, std::pair<int, double>> votes;  // user -> (votes, summed confidence)
  for (const auto& f : window_) {
    if (!f.user) continue;
    auto& v = votes[*f.user];
    ++v.first;
    v.second += f.confidence;
  }
  // the user with the most votes, the active one on a tie, is confirmed with T votes whose mean
  // confidence reaches the floor
  const std::pair<int, double>* best = nullptr;
  const std::string* best_user = nullptr;
  for (const auto& [user, v] : votes) {
    if (!best || v.first > best->first || (v.first == best->first && active_ && user == *active_)) best = &v, best_user = &user;
  }
  if (best && best->first >= options_.threshold && best->second / best->first >= options_.min_mean_confidence) {
    active_ = *best_user;
    return active_;
  }
  // the active user ends once T of the last W frames do not name them (nobody, or others)
  if (active_) {
    const auto mine = votes.find(*active_);
    const int theirs = mine == votes.end() ? 0 : mine->second.first;
    if (int(window_.size()) - theirs >= options_.threshold) active_.reset();
  }
  return active_;
}

void TemporalVote::Reset() {
  window_.clear();
  active_.reset();
}

// ---------------------------------------------------------------------------------------------
// Identifier

Identifier::Identifier(MatchOptions backend_match, const IdentitySetup& setup)
    : match_(setup.match.value_or(backend_match)), vote_(setup.vote) {
  if (setup.best_of) match_.best_of = *setup.best_of;
  if (setup.margin) match_.margin = *setup.margin;
  if (match_.best_of < 1) throw InputError("--identity-best-of", "", "must be at least 1");
  if (!(match_.margin >= 0)) throw InputError("--identity-margin", "", "must be 0 or more");
}

FrameIdentity Identifier::Match(const FaceEmbedding& embedding) const {
  FrameIdentity out;
  out.face_found = true;
  out.face = embedding.face;
  out.embedding = embedding.vector;
  const bool cosine = match_.metric == Metric::kCosine;
  double best = cosine ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
  double second = best;  // the second-nearest user's score
  std::vector<double> scores;
  for (const auto& [user, templates] : gallery_) {
    if (templates.empty()) continue;
    scores.clear();
    for (const auto& t : templates) scores.push_back(CompareEmbeddings(match_.metric, embedding.vector, t));
    // the user's score: the mean of their best_of most similar templates
    const size_t k = std::min(scores.size(), size_t(std::max(1, match_.best_of)));
    if (cosine) std::partial_sort(scores.begin(), scores.begin() + std::ptrdiff_t(k), scores.end(), std::greater<>());
    else std::partial_sort(scores.begin(), scores.begin() + std::ptrdiff_t(k), scores.end());
    double d = 0;
    for (size_t i = 0; i < k; ++i) d += scores[i] / double(k);
    if (cosine ? d > best : d < best) {
      second = best, best = d, out.nearest_user = user;
    } else if (cosine ? d > second : d < second) {
      second = d;
    }
  }
  if (out.nearest_user.empty()) return out;
  out.distance = best;
  // open-set: the nearest must also stand out from the second-nearest (no second: nothing to beat)
  const bool clear = std::isinf(second) || std::abs(best - second) >= match_.margin;
  if (IsMatch(match_, best) && clear) out.user = out.nearest_user;
  out.confidence = MatchConfidence(match_, best);
  return out;
}

FrameIdentity Identifier::Identify(const FaceFrame& frame) {
  const auto start = std::chrono::steady_clock::now();
  FrameIdentity out;
  if (auto e = Embed(frame)) out = Match(*e);
  out.elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return out;
}

std::optional<std::string> Identifier::Observe(const FaceFrame& frame) {
  last_ = Identify(frame);
  return active_ = vote_.Push(last_);
}

void Identifier::SetGallery(Gallery gallery) {
  const size_t length = embedding_size();
  for (const auto& [user, templates] : gallery) {
    for (const auto& t : templates) {
      if (t.empty()) throw InputError("gallery", user, "an empty template");
      if (t.size() != length) {
        throw InputError("gallery", user, "a template of " + std::to_string(t.size()) + " numbers; " + model_id() + " makes " +
                                              std::to_string(length) + " (a template of another model?)");
      }
    }
  }
  gallery_ = std::move(gallery);
}

// ---------------------------------------------------------------------------------------------
// The face crop

cv::Mat FaceCrop(const cv::Mat& rgb, const std::array<double, 4>& box, int size_px, double scale) {
  if (size_px < 8 || !(scale > 0)) throw std::invalid_argument("identity: a face crop needs a side of 8 px or more and a positive scale");
  const double cx = 0.5 * (box[0] + box[2]), cy = 0.5 * (box[1] + box[3]);
  const double side = std::max(2.0, scale * std::max(box[2] - box[0], box[3] - box[1]));
  // an affine map from the square around the face to the crop, edge pixels repeated past the border
  const double s = size_px / side;
  cv::Mat map = (cv::Mat_<double>(2, 3) << s, 0, -s * (cx - side / 2), 0, s, -s * (cy - side / 2));
  cv::Mat crop;
  cv::warpAffine(rgb, crop, map, cv::Size(size_px, size_px), cv::INTER_AREA, cv::BORDER_REPLICATE);
  return crop;
}

// ---------------------------------------------------------------------------------------------
// The factory table

namespace {

struct Backend {
  const char* name;
  std::unique_ptr<Identifier> (*make)(const IdentitySetup&);
  bool needs_ground_truth;  // IdentitySetup::truth must be given; it sees no faces
};
constexpr Backend kBackends[] = {
    {"embedded", internal::MakeEmbeddedIdentifier, false},
    {"sface", internal::MakeSfaceIdentifier, false},
    {"oracle", internal::MakeOracleIdentifier, true},
};

const Backend& BackendNamed(std::string_view name) { return FindBackend(kBackends, name, "--identity", "identity"); }

}  // namespace

std::vector<std::string> IdentifierBackendNames() { return BackendNamesOf(kBackends); }

std::string DefaultIdentityBackend() { return kBackends[0].name; }

std::unique_ptr<Identifier> MakeIdentifier(std::string_view name, const IdentitySetup& setup) { return BackendNamed(name).make(setup); }

bool IdentityNeedsGroundTruth(std::string_view name) { return BackendNamed(name).needs_ground_truth; }

}  // namespace hitf::identity
