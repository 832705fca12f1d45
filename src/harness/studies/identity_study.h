// hitf_harness studies: face training data for the embedded identifier, and the identity study.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "harness/faces.h"
#include "harness/progress.h"
#include "identity/identity.h"
#include "sim/sim.h"

namespace hitf::harness {

/// `hitf face-dataset`: face-camera frames of synthetic "train" identities for training the
/// embedded detector and embedder.
struct FaceDatasetOptions {
  int identities = 300;
  int frames_per_identity = 30;
  double empty_share = 0.08;          // frames with the seat empty (the detector's negatives)
  uint64_t seed = 7;
  sim::FaceVariation variation;
  std::filesystem::path out;
};
/// Writes into options.out (staged; replaced whole): detector/frames.npy (uint8 [N, 96, 128, 3],
/// the frame shrunk as the detector sees it), detector/targets.npy (float32 [N, 5]: presence and the
/// true face box's cx, cy, w, h over the frame's size), crops/crops.npy (uint8 [M, 64, 64, 3]:
/// FaceCrop around the true box, jittered as a detector errs), crops/labels.json (each crop's
/// identity index), samples/*.png (frames to look at) and dataset.json. Returns dataset.json's content.
nlohmann::json WriteFaceDataset(const FaceDatasetOptions& options, const ProgressFn& progress = {});

/// `hitf identity-eval`: enroll a gallery, probe with fresh frames, score frames and vote windows.
struct IdentityEvalOptions {
  std::vector<FaceSubject> subjects;  // every one is probed; those enrolled are the gallery (see EvaluateIdentity)
  int frames = 40;                    // probe frames per subject and lighting
  int enroll_frames = 10;
  int switch_frames = 30;             // frames after a change of user, for the switch delay
  std::vector<std::string> lighting = {"bright", "dim"};
  std::string identity = "embedded";
  identity::IdentitySetup setup;
  uint64_t seed = 5000011;            // probe frames never drawn in training
  std::filesystem::path out;          // eval.json, summary.md, roc.csv (+ roc.png by tools/plot/identity)
};
/// Enrolls the gallery in bright light (five subjects in eight: index % 4 != 1 and index % 8 != 7;
/// the others are impostors, and those at index % 8 == 7 look like a gallery member), then per
/// lighting probes each subject with `frames` frames through the vote. Per frame and per vote window:
/// FAR (an impostor's frames or windows naming an enrolled person, over the impostors'), FRR (a
/// gallery member's frames or windows not naming them, over theirs) and misidentification; the
/// switch delay (frames from a real change of user to the vote confirming the new one); the
/// verification ROC and EER; time per frame. Returns eval.json.
nlohmann::json EvaluateIdentity(const IdentityEvalOptions& options, const ProgressFn& progress = {});
/// The eval's tables as markdown.
std::string IdentityEvalMarkdown(const nlohmann::json& eval);

}  // namespace hitf::harness
