// StagedFolder, the output marker and lock, and the inputs-inside-output rule.
#include "common/output_folder.h"

#include <stdio.h>  // renameat2
#include <fcntl.h>  // AT_FDCWD, open
#include <signal.h>
#include <sys/file.h>  // flock
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>

#include <nlohmann/json.hpp>

#include "common/common.h"

namespace hitf {
namespace {

std::string HostName() {
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  std::string name;
  for (char c : std::string(host)) name += (std::isalnum(static_cast<unsigned char>(c)) || c == '-') ? c : '_';
  return name.empty() ? "host" : name;
}

// the process's umask, read without changing it (umask() would, for every thread at once)
mode_t CurrentUmask() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("Umask:", 0) == 0) return mode_t(std::strtol(line.c_str() + 6, nullptr, 8));
  }
  return 022;
}

// the output locks this process holds: folder -> (descriptor, holders)
std::mutex& HeldLocksMutex() {
  static std::mutex m;
  return m;
}
std::map<std::string, std::pair<int, int>>& HeldLocks() {
  static std::map<std::string, std::pair<int, int>> held;
  return held;
}

// takes the exclusive lock of `final`'s lock file (".NAME.lock" beside it, kept: removing a lock
// file races with a process about to take it); returns its descriptor, BusyError when held
int TakeLock(const std::filesystem::path& final, const std::string& shown) {
  const std::filesystem::path lock = final.parent_path() / ("." + final.filename().string() + ".lock");
  std::error_code ec;
  std::filesystem::create_directories(final.parent_path(), ec);
  if (ec) throw InputError(shown, "", "cannot create its parent folder: " + ec.message());
  const int fd = open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0) throw InputError(shown, "", "cannot create its lock file " + lock.string() + " (" + std::strerror(errno) + ")");
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int saved = errno;
    char holder[128] = "";
    const ssize_t n = pread(fd, holder, sizeof holder - 1, 0);
    close(fd);
    if (saved == EWOULDBLOCK) {
      throw BusyError(shown + ": another hitf run is writing this folder (" + std::string(holder, size_t(std::max<ssize_t>(n, 0))) +
                      "); wait for it to end or choose another --out");
    }
    throw InputError(shown, "", "cannot lock " + lock.string() + " (" + std::strerror(saved) + ")");
  }
  const std::string me = "process " + std::to_string(getpid()) + " on " + HostName();
  // the holder's name is only for the message: the lock holds whether or not it is written
  (void)!(ftruncate(fd, 0) == 0 && pwrite(fd, me.data(), me.size(), 0) >= 0);
  return fd;
}

}  // namespace

OutputLock::OutputLock(const std::filesystem::path& final_path, const std::string& shown) {
  key_ = std::filesystem::absolute(final_path).lexically_normal().string();
  std::lock_guard<std::mutex> guard(HeldLocksMutex());
  auto& held = HeldLocks();
  if (auto it = held.find(key_); it != held.end()) {
    ++it->second.second;
    return;
  }
  held[key_] = {TakeLock(final_path, shown), 1};
}

OutputLock::~OutputLock() {
  std::lock_guard<std::mutex> guard(HeldLocksMutex());
  auto& held = HeldLocks();
  auto it = held.find(key_);
  if (it == held.end() || --it->second.second > 0) return;
  close(it->second.first);
  held.erase(it);
}

bool ProcessHasEnded(long pid) {
  if (pid <= 0) return false;
  if (kill(pid_t(pid), 0) != 0) return errno == ESRCH;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  const size_t close = line.rfind(')');  // "pid (name) S ...": the name may hold spaces and parentheses
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] == 'Z';
}

void SweepSiblingsOfEndedProcesses(const std::filesystem::path& final, const std::string& prefix) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(final.parent_path(), ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0 || entry.is_symlink(ec)) continue;
    const std::string rest = name.substr(prefix.size());  // "PID" or "PID-XXXXXX"
    if (rest.empty() || !std::isdigit(static_cast<unsigned char>(rest[0]))) continue;
    const long pid = std::strtol(rest.c_str(), nullptr, 10);
    if (pid == getpid() || !ProcessHasEnded(pid)) continue;  // alive, or not ours to judge
    std::filesystem::remove_all(entry.path(), ec);
  }
}

bool IsInside(const std::filesystem::path& path, const std::filesystem::path& folder) {
  if (path.empty()) return false;
  std::error_code ec;
  const auto p = std::filesystem::weakly_canonical(std::filesystem::absolute(path), ec);
  const auto f = std::filesystem::weakly_canonical(std::filesystem::absolute(folder), ec);
  auto fi = f.begin(), pi = p.begin();
  for (; fi != f.end() && !fi->empty(); ++fi, ++pi) {
    if (pi == p.end() || *pi != *fi) return false;
  }
  return true;
}

std::string OutputKindOf(const std::filesystem::path& folder) {
  const std::filesystem::path marker = folder / kOutputMarkerFile;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(std::filesystem::symlink_status(marker, ec))) return "";  // a link is not hitf's
  try {
    const nlohmann::json m = ReadJsonFile(marker, JsonLimits{size_t(1) << 16, size_t(1) << 16, 4});
    if (!m.is_object() || m.value("tool", "") != "hitf" || !m.contains("kind") || !m["kind"].is_string()) return "";
    return m["kind"].get<std::string>();
  } catch (const InputError&) {
    return "";
  }
}

void CopyWithoutLinks(const std::filesystem::path& from, const std::filesystem::path& to) {
  std::error_code ec;
  const auto status = std::filesystem::symlink_status(from, ec);
  if (!std::filesystem::exists(status)) return;
  if (std::filesystem::is_symlink(status)) throw InputError(from.string(), "", "is a link: hitf copies no links into its output");
  if (std::filesystem::is_regular_file(status)) {
    std::filesystem::copy_file(from, to);
    return;
  }
  if (!std::filesystem::is_directory(status)) throw InputError(from.string(), "", "is not a file or a folder (a device, a pipe or a socket): not copied");
  std::filesystem::create_directories(to);
  for (const auto& entry : std::filesystem::directory_iterator(from)) CopyWithoutLinks(entry.path(), to / entry.path().filename());
}

void RefuseInputsInside(const std::vector<NamedInput>& inputs, const std::filesystem::path& out) {
  for (const auto& input : inputs) {
    std::error_code ec;
    if (input.path.empty() || !std::filesystem::exists(input.path, ec)) continue;
    if (IsInside(input.path, out)) {
      throw InputError(input.what, "", input.path.string() + " lies inside the output folder " + out.string() +
                                           ", which is replaced whole; keep it elsewhere or choose another output folder");
    }
  }
}

std::filesystem::path StagedFolder::CheckReplaceable(const std::filesystem::path& final_path, const std::string& kind) {
  const std::string shown = final_path.string();
  if (shown.empty()) throw InputError("--out", "", "needs a folder name");
  std::filesystem::path final = std::filesystem::absolute(final_path).lexically_normal();
  if (!final.has_filename()) final = final.parent_path();  // "out/" names "out"
  std::error_code ec;
  const auto status = std::filesystem::symlink_status(final, ec);
  if (std::filesystem::exists(status)) {
    if (std::filesystem::is_symlink(status)) throw InputError(shown, "", "is a link, so it is not replaced; name the folder itself");
    if (!std::filesystem::is_directory(status)) throw InputError(shown, "", "exists and is not a folder");
    if (!std::filesystem::is_empty(final, ec)) {
      const std::string found = OutputKindOf(final);
      if (found.empty()) {
        throw InputError(shown, "", std::string("is a folder with other files in it and no ") + kOutputMarkerFile +
                                        " (hitf's output marker), so it is not replaced; choose a new or empty folder");
      }
      if (found != kind) {
        throw InputError(shown, "", "holds the output of hitf " + found + ", not of hitf " + kind + ", so it is not replaced; choose another folder");
      }
    }
  }
  return final;
}

StagedFolder::StagedFolder(std::filesystem::path final_path, std::string kind) {
  const std::string shown = final_path.string();
  final_ = CheckReplaceable(final_path, kind);
  std::error_code ec;
  std::filesystem::create_directories(final_.parent_path(), ec);
  if (ec) throw InputError(shown, "", "cannot create its parent folder: " + ec.message());
  lock_.emplace(final_, shown);
  try {
    CheckReplaceable(final_path, kind);  // again under the lock: a run that ended meanwhile may have made it
    // a unique name per run (host, process and random suffix): runs on machines that share the
    // folder, or in containers with equal process ids, never meet
    const std::string prefix = "." + final_.filename().string() + ".partial-" + HostName() + "-";
    SweepSiblingsOfEndedProcesses(final_, prefix);
    std::string pattern = (final_.parent_path() / (prefix + std::to_string(getpid()) + "-XXXXXX")).string();
    if (!mkdtemp(pattern.data())) {
      throw InputError(shown, "", "cannot create a folder beside it to write into (" + std::string(std::strerror(errno)) +
                                      "): the folder that holds it must be writable");
    }
    staging_ = pattern;
    // mkdtemp makes the folder private (0700); the results get the permissions any new folder would
    std::filesystem::permissions(staging_, static_cast<std::filesystem::perms>(0777 & ~CurrentUmask()), ec);
    const nlohmann::json marker = {{"tool", "hitf"}, {"kind", kind}, {"version", std::string(ToolVersion())}};
    std::ofstream out(staging_ / kOutputMarkerFile);
    out << marker.dump() << "\n";
    if (!out) throw std::runtime_error("cannot write " + (staging_ / kOutputMarkerFile).string());
  } catch (...) {
    if (!staging_.empty()) std::filesystem::remove_all(staging_, ec);
    throw;
  }
}

StagedFolder::~StagedFolder() {
  if (!keep_) {  // kept: a finished run whose move failed, its results where the error said
    std::error_code ec;
    std::filesystem::remove_all(staging_, ec);  // after Commit() it holds the previous folder
  }
}

void StagedFolder::Commit() {
  if (committed_) return;
  std::error_code ec;
  const bool exists = std::filesystem::exists(final_, ec);
  // one rename either way: exchanged with the previous folder, or moved into a free name
  int rc = exists ? renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, final_.c_str(), RENAME_EXCHANGE)
                  : renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, final_.c_str(), RENAME_NOREPLACE);
  if (rc != 0 && (errno == EINVAL || errno == ENOSYS || errno == EOPNOTSUPP)) {
    // a file system without renameat2's flags (NFS, CIFS, some FUSE): two plain renames, with
    // the previous folder moved back if the second fails
    if (!exists) {
      rc = std::rename(staging_.c_str(), final_.c_str());
    } else {
      std::filesystem::path previous = staging_;
      previous += ".previous";
      rc = std::rename(final_.c_str(), previous.c_str());
      if (rc == 0) {
        rc = std::rename(staging_.c_str(), final_.c_str());
        const int saved = errno;
        if (rc != 0) std::rename(previous.c_str(), final_.c_str());
        else std::filesystem::rename(previous, staging_, ec);  // removed with the staging folder
        errno = saved;
      }
    }
  }
  if (rc != 0) {
    keep_ = true;
    throw std::runtime_error("cannot move the finished output into " + final_.string() + " (" + std::strerror(errno) +
                             "); it is complete in " + staging_.string());
  }
  committed_ = true;
}


}  // namespace hitf
