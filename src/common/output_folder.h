// The one rule for output folders: what hitf may replace, what it may delete, and who may write
// there at a time. Every command that writes a folder (ablation, merge, render, dataset,
// face-dataset, perception-eval, identity-eval, arm-eval, compare) writes it through StagedFolder.
#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace hitf {

/// Another process holds what a command needs to write (an output folder, a store): exit code 5,
/// not the bad-input code; the same command succeeds once the other is done.
class BusyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The marker every hitf output folder holds: {"tool": "hitf", "kind": KIND, "version": ...}. A
/// folder is taken for hitf's output only by this file, never by the name of any other.
constexpr char kOutputMarkerFile[] = ".hitf-output.json";

/// Whether process `pid` of this host has ended: it does not exist, or it is a zombie (killed, and
/// not yet reaped by a parent that may never reap it). False when it cannot be told.
bool ProcessHasEnded(long pid);

/// Removes what processes of this host that have ended (killed, or stopped by a fatal error before
/// their destructors ran) left beside `final`: the entries of its folder named `prefix` + their
/// process id (+ anything after it). Links, live processes and this one's are left alone.
void SweepSiblingsOfEndedProcesses(const std::filesystem::path& final, const std::string& prefix);

/// Whether `path` is `folder` or lies inside it (after resolving links and ".."); false for an
/// empty path.
bool IsInside(const std::filesystem::path& path, const std::filesystem::path& folder);

/// The kind recorded in `folder`'s marker; "" when it holds none or one hitf did not write.
std::string OutputKindOf(const std::filesystem::path& folder);

/// The exclusive lock on writing an output folder: flock on ".NAME.lock" beside it, held for the
/// object's life. BusyError when another process holds it; a process that already holds it (a
/// command that locks its folder at the start and stages it at the end) takes it again at once.
class OutputLock {
 public:
  /// `shown` names the folder in messages (as the user wrote it).
  OutputLock(const std::filesystem::path& final_path, const std::string& shown);
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  ~OutputLock();

 private:
  std::string key_;
};

/// An output folder written atomically: files go into a hidden temporary sibling
/// (".NAME.partial-HOST-PID-XXXXXX", so the folder holding `final_path` must be writable), and
/// Commit() swaps it into place in one rename (renameat2 RENAME_EXCHANGE; on file systems without
/// it, two renames). The previous folder, if any, is then removed. Destroyed without Commit(), it
/// removes the temporary sibling, so a failed run leaves the previous folder exactly as it was;
/// siblings left by killed processes of this host are removed by the next StagedFolder of the
/// same name.
///
/// What may be replaced: a `final_path` that exists and is not empty is replaced only when its
/// marker (kOutputMarkerFile) says hitf wrote it as output of the same `kind` ("ablation",
/// "render", ...); anything else is refused with an InputError, so a folder of the user's is never
/// replaced. The staged folder gets the marker at once. Who writes: the constructor takes an
/// exclusive lock (flock on ".NAME.lock" beside it) for the object's life, so a second run on the
/// same folder fails at once with BusyError instead of silently winning.
class StagedFolder {
 public:
  StagedFolder(std::filesystem::path final_path, std::string kind);
  /// The constructor's checks of `final_path` alone (nothing is created, no lock is taken):
  /// InputError when it may not be replaced. Returns it absolute and normalized.
  static std::filesystem::path CheckReplaceable(const std::filesystem::path& final_path, const std::string& kind);
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;
  ~StagedFolder();
  /// Where to write now (the temporary sibling).
  const std::filesystem::path& path() const { return staging_; }
  const std::filesystem::path& final_path() const { return final_; }
  /// Puts the staged folder in place of `final_path`. Throws std::runtime_error if that fails: the
  /// previous folder is then untouched, and the finished output stays in path(), which the error names.
  void Commit();

 private:
  std::filesystem::path final_;
  std::optional<OutputLock> lock_;
  std::filesystem::path staging_;
  bool committed_ = false, keep_ = false;
};

/// Copies `from` (a file, or a folder with everything in it) to `to` without following a link: a
/// link, device, pipe or socket anywhere in it is an InputError naming it, so a copy never brings
/// in what lies elsewhere. Does nothing when `from` does not exist.
void CopyWithoutLinks(const std::filesystem::path& from, const std::filesystem::path& to);

/// One input of a command, for RefuseInputsInside: what names it (an option, an environment
/// variable) and its path.
struct NamedInput {
  std::string what;
  std::filesystem::path path;
};

/// The rule that no command deletes or replaces a folder that holds one of its inputs: throws
/// InputError naming the first input (of those that exist) that is `out` or lies inside it.
void RefuseInputsInside(const std::vector<NamedInput>& inputs, const std::filesystem::path& out);

}  // namespace hitf
