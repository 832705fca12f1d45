// hitf_dnn: loading ONNX models through OpenCV DNN with errors that name the file and the option
// that gave it, for every module that runs a network (perception, identity).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

namespace hitf::dnn {

/// Throws InputError naming `option` when `path` is empty, and naming the file when it is missing,
/// a folder or empty; `what` says what the file should be ("the YuNet face detector ONNX").
void RequireModelFile(const std::filesystem::path& path, const std::string& option, const std::string& what);

/// OpenCV's message on one line, without the "> " quoting its importer wraps around nested errors.
std::string CvReason(const cv::Exception& e);

/// Loads an ONNX model for the CPU (OpenCV's own backend). InputError naming the file and `option`
/// when OpenCV cannot load it or loads no network.
cv::dnn::Net LoadOnnx(const std::filesystem::path& path, const std::string& option);

/// The first 12 hex digits of the file's FNV-1a 64 hash: which model file made an output (stored
/// beside face templates, so that templates of another model are never compared). InputError
/// naming the file and `option` when it cannot be read.
std::string FileFingerprint(const std::filesystem::path& path, const std::string& option);

/// The file's SHA-256 (FIPS 180-4) as 64 lowercase hex digits. InputError naming the file and
/// `option` when it cannot be read.
std::string FileSha256(const std::filesystem::path& path, const std::string& option);

/// Checks a model file against the digest its manifest records: InputError naming `manifest_field`
/// ("manifest.json: sha256") when it differs (a damaged file, or one the manifest was not written
/// for). An empty `expected` (a manifest from before digests were recorded) checks nothing.
void RequireDigest(const std::filesystem::path& model, const std::string& expected, const std::string& manifest_field);

/// InputError naming the model file when a dry run's outputs hold a NaN or an infinity: weights
/// that are damaged, which would otherwise pass as a model that never detects anything.
void RequireFiniteOutputs(const std::vector<cv::Mat>& outputs, const std::filesystem::path& model);

}  // namespace hitf::dnn
