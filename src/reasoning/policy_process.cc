// The exec backend's child process: spawned through /bin/sh -c in its own process group, its stdin
// and stdout one end of a socket pair (so a policy that dies never raises SIGPIPE in hitf: every
// send is MSG_NOSIGNAL), its stderr a log file; a deadline on every read and write.
#include "reasoning/internal/policy_process.h"

#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

extern char** environ;

namespace hitf::reasoning::internal {
namespace {

using Clock = std::chrono::steady_clock;

/// How long ReadLine polls without sleeping before it blocks.
constexpr double kSpinBeforeSleep_s = 0.002;

Clock::time_point DeadlineIn(double seconds) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

double SecondsLeft(Clock::time_point deadline) {
  return std::chrono::duration<double>(deadline - Clock::now()).count();
}

std::string Seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", s);
  return text;
}

std::string Errno(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

// hitf's environment for the child, with PYTHONUNBUFFERED=1 unless it is set (Python writes its
// stdout through unless told otherwise: an interpreter with no flush still answers)
std::vector<std::string> ChildEnvironment() {
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e) env_strings.emplace_back(*e);
  bool has_unbuffered = false;
  for (const auto& e : env_strings) has_unbuffered |= e.rfind("PYTHONUNBUFFERED=", 0) == 0;
  if (!has_unbuffered) env_strings.emplace_back("PYTHONUNBUFFERED=1");
  return env_strings;
}

}  // namespace

StderrDrain::StderrDrain(int read_fd, int log_fd, size_t cap) : read_fd_(read_fd), log_fd_(log_fd) {
  thread_ = std::thread([this, cap] { Run(cap); });
}

StderrDrain::~StderrDrain() {
  stop_ = true;
  thread_.join();
  close(read_fd_);
  close(log_fd_);
}

void StderrDrain::Run(size_t cap) {
  struct stat st {};
  size_t size = fstat(log_fd_, &st) == 0 ? size_t(st.st_size) : 0;
  bool truncated = size >= cap;
  char chunk[65536];
  // polled in slices, so that a child of the policy that keeps the pipe open cannot hold the thread;
  // once told to stop, what is in the pipe already is still written (64 chunks at most)
  for (int after_stop = 0; after_stop < 64;) {
    const bool stopping = stop_;
    after_stop += stopping;
    pollfd p{read_fd_, POLLIN, 0};
    const int ready = poll(&p, 1, stopping ? 0 : 50);
    if (ready < 0 && errno != EINTR) return;
    if (ready <= 0) {
      if (stopping) return;
      continue;
    }
    const ssize_t n = read(read_fd_, chunk, sizeof chunk);
    if (n == 0 || (n < 0 && errno != EINTR && errno != EAGAIN)) return;  // every writer has closed it
    if (n < 0 || truncated) continue;
    const size_t keep = std::min(size_t(n), cap - size);
    if (keep > 0 && write(log_fd_, chunk, keep) > 0) size += keep;
    if (keep < size_t(n)) {
      const std::string note = "\n--- hitf: this log reached its cap of " + std::to_string(cap >> 20) + " MiB; the rest of the policy's stderr is dropped\n";
      (void)!write(log_fd_, note.data(), note.size());
      truncated = true;
    }
  }
}

PolicyProcess::PolicyProcess(PolicyCommandOptions options) : options_(std::move(options)) {
  if (options_.command.find_first_not_of(" \t") == std::string::npos) {
    throw InputError("policy.command", "", "the exec backend needs a command (--policy-cmd \"CMD ARGS\")");
  }
  if (const std::string error = Start(); !error.empty()) {
    throw InputError("policy.command", "", "the policy '" + options_.command + "' did not start: " + error +
                                               (options_.stderr_log.empty() ? std::string() : " (its stderr: " + options_.stderr_log.string() + ")"));
  }
}

PolicyProcess::~PolicyProcess() { Stop(2.0); }

std::string PolicyProcess::Spawn() {
  int sv[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) return Errno("cannot make its pipe");
  int log_fd = -1, err_pipe[2] = {-1, -1};
  if (!options_.stderr_log.empty()) {
    log_fd = open(options_.stderr_log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log_fd < 0) {
      const std::string error = Errno(("cannot open its stderr log " + options_.stderr_log.string()).c_str());
      close(sv[0]), close(sv[1]);
      return error;
    }
    const std::string banner = "--- hitf: starting the policy: " + options_.command + "\n";
    (void)!write(log_fd, banner.data(), banner.size());
    if (pipe2(err_pipe, O_CLOEXEC) != 0) {
      const std::string error = Errno("cannot make its stderr pipe");
      close(sv[0]), close(sv[1]), close(log_fd);
      return error;
    }
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, sv[1], STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&actions, sv[1], STDOUT_FILENO);
  if (log_fd >= 0) posix_spawn_file_actions_adddup2(&actions, err_pipe[1], STDERR_FILENO);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  // its own process group (a hang is stopped with its children), default signal handling, nothing blocked
  sigset_t all, none;
  sigfillset(&all);
  sigemptyset(&none);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setsigdefault(&attr, &all);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
  std::vector<std::string> env_strings = ChildEnvironment();
  std::vector<char*> envp;
  for (auto& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string shell = "/bin/sh", dash_c = "-c", command = options_.command;
  char* argv[] = {shell.data(), dash_c.data(), command.data(), nullptr};
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, "/bin/sh", &actions, &attr, argv, envp.data());
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  close(sv[1]);
  if (log_fd >= 0) {
    close(err_pipe[1]);
    stderr_drain_ = std::make_unique<StderrDrain>(err_pipe[0], log_fd, options_.max_stderr_log_bytes);
  }
  if (rc != 0) {
    close(sv[0]);
    stderr_drain_.reset();
    return std::string("cannot start: ") + std::strerror(rc);
  }
  pid_ = pid;
  fd_ = sv[0];
  buffer_.clear();
  return "";
}

std::string PolicyProcess::Handshake() {
  std::string error;
  const nlohmann::json hello = {{"protocol", kPolicyProtocol}, {"version", kPolicyProtocolVersion}};
  std::string line;
  std::string write_error;
  const bool sent = WriteLine(JsonText(hello), options_.startup_timeout_s, write_error);
  // what it printed before it stopped reading (a command that exits at once) still tells why
  line = ReadLine(sent ? options_.startup_timeout_s : 0.2, error);
  if (line.empty() && !sent) error = write_error;
  if (!line.empty()) error.clear();
  if (error.empty()) {
    nlohmann::json reply;
    try {
      reply = ParseJsonText(line);
    } catch (const std::exception&) {
      error = "answered the handshake with '" + line.substr(0, 200) + "', not JSON";
    }
    if (error.empty()) {
      if (!reply.is_object() || reply.value("protocol", nlohmann::json()) != kPolicyProtocol) {
        error = "answered the handshake with " + JsonText(reply).substr(0, 200) + "; expected {\"protocol\": \"hitf-policy\", \"version\": 1}";
      } else if (reply.value("version", nlohmann::json()) != kPolicyProtocolVersion) {
        error = "speaks version " + JsonText(reply.value("version", nlohmann::json())) + " of the protocol; this hitf speaks version " +
                std::to_string(kPolicyProtocolVersion);
      } else if (reply.contains("name") && reply["name"].is_string()) {
        policy_name_ = reply["name"].get<std::string>();
      }
    }
  }
  return error;
}

std::string PolicyProcess::Start() {
  if (std::string error = Spawn(); !error.empty()) return error;
  const std::string error = Handshake();
  if (!error.empty()) {
    Stop(0.5);
    return error;
  }
  return "";
}

void PolicyProcess::Stop(double grace_s) {
  if (fd_ >= 0) {
    shutdown(fd_, SHUT_RDWR);  // the policy reads the end of its input and can exit on its own
    close(fd_);
    fd_ = -1;
  }
  if (pid_ <= 0) return;
  const auto deadline = DeadlineIn(grace_s);
  int status = 0;
  while (waitpid(pid_, &status, WNOHANG) == 0) {
    if (SecondsLeft(deadline) <= 0) {
      kill(-pid_, SIGKILL);
      waitpid(pid_, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(-pid_, SIGKILL);  // whatever it left behind in its group
  pid_ = -1;
  stderr_drain_.reset();
}

std::string PolicyProcess::ExitDescription() {
  if (pid_ <= 0) return "is not running";
  int status = 0;
  // it closed its output: give it a moment to finish exiting before asking how
  pid_t done = 0;
  for (int i = 0; i < 100 && (done = waitpid(pid_, &status, WNOHANG)) == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (done != pid_) return "closed its output";
  kill(-pid_, SIGKILL);
  pid_ = -1;
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "was killed by signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  return "stopped";
}

bool PolicyProcess::WriteLine(const std::string& line, double timeout_s, std::string& error) {
  const auto deadline = DeadlineIn(timeout_s);
  const std::string data = line + "\n";
  size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n = send(fd_, data.data() + sent, data.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      sent += size_t(n);
      continue;
    }
    const int send_errno = errno;
    if (n < 0 && send_errno == EINTR) continue;
    if (n < 0 && send_errno != EAGAIN && send_errno != EWOULDBLOCK) {
      error = "exited: it " + ExitDescription() + " (sending: " + std::strerror(send_errno) + ")";
      return false;
    }
    const double left = SecondsLeft(deadline);
    if (left <= 0) {
      error = "timeout: it did not read its input within " + Seconds(timeout_s);
      return false;
    }
    pollfd p{fd_, POLLOUT, 0};
    poll(&p, 1, int(left * 1000) + 1);
  }
  return true;
}

std::string PolicyProcess::ReadLine(double timeout_s, std::string& error) {
  const auto deadline = DeadlineIn(timeout_s);
  for (;;) {
    if (const size_t end = buffer_.find('\n'); end != std::string::npos) {
      std::string line = buffer_.substr(0, end);
      buffer_.erase(0, end + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.find_first_not_of(" \t") == std::string::npos) continue;  // blank lines are not answers
      return line;
    }
    if (buffer_.size() > options_.max_answer_bytes) {
      error = "malformed: an answer line longer than " + std::to_string(options_.max_answer_bytes) + " bytes";
      return "";
    }
    const double left = SecondsLeft(deadline);
    if (left <= 0) {
      error = "timeout: no answer within " + Seconds(timeout_s);
      return "";
    }
    // a short spin before sleeping: waking a process that sleeps in poll() costs about 0.2 ms on
    // a virtual machine, more than a fast policy's whole answer (the spin yields the core to others)
    int ready = 0;
    for (const auto spin_end = DeadlineIn(std::min(left, kSpinBeforeSleep_s)); ready == 0 && Clock::now() < spin_end;) {
      pollfd p{fd_, POLLIN, 0};
      ready = poll(&p, 1, 0);
      if (ready == 0) sched_yield();
    }
    if (ready == 0) {
      // in slices: a policy that exits while a child of it keeps the pipe open sends no end of file
      pollfd p{fd_, POLLIN, 0};
      ready = poll(&p, 1, std::min(int(left * 1000) + 1, 100));
      siginfo_t info{};
      if (ready == 0 && waitid(P_PID, id_t(pid_), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == pid_) {
        error = "exited: it " + ExitDescription() + " before answering (a process it started still holds its pipe)";
        return "";
      }
    }
    if (ready < 0 && errno != EINTR) {
      error = Errno("exited: poll");
      return "";
    }
    if (ready <= 0) continue;
    char chunk[65536];
    const ssize_t n = recv(fd_, chunk, sizeof chunk, MSG_DONTWAIT);
    if (n > 0) {
      buffer_.append(chunk, size_t(n));
    } else if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
      error = "exited: it " + ExitDescription() + " before answering";
      return "";
    }
  }
}

PolicyReply PolicyProcess::Ask(const nlohmann::json& query) {
  PolicyReply reply;
  if (fd_ < 0) {
    if (!dead_reason_.empty()) {
      reply.failure = "not_running: " + dead_reason_;
      return reply;
    }
    if (restarts_ >= options_.max_restarts) {
      dead_reason_ = "stopped after " + std::to_string(restarts_) + " restart(s) (max_restarts)";
      reply.failure = "not_running: " + dead_reason_;
      return reply;
    }
    ++restarts_;
    if (const std::string error = Start(); !error.empty()) {
      dead_reason_ = "restart " + std::to_string(restarts_) + " failed: " + error;
      reply.failure = "not_running: " + dead_reason_;
      return reply;
    }
  }
  std::string error;
  std::string line;
  if (WriteLine(JsonText(query), options_.timeout_s, error)) line = ReadLine(options_.timeout_s, error);
  if (error.empty()) {
    try {
      reply.answer = ParseJsonText(line);
      return reply;
    } catch (const std::exception&) {
      error = "malformed: the answer is not JSON: '" + OneLine(line.substr(0, 200)) + "'";
    }
  }
  // out of step with the policy from here on: stop it, and start it afresh for the next query
  reply.failure = error + " (the policy is restarted for the next decision)";
  Stop(0.0);
  return reply;
}

}  // namespace hitf::reasoning::internal
