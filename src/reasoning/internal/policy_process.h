// A placement policy in another process: the exec backend's child, spoken to in JSONL over a
// socket pair (its stdin and stdout). Private to src/reasoning.
#pragma once

#include <sys/types.h>

#include <atomic>
#include <memory>
#include <thread>

#include <string>

#include "reasoning/internal/backends.h"

namespace hitf::reasoning::internal {

/// The protocol spoken on the pipe: the first line each way is the handshake
/// {"protocol": "hitf-policy", "version": 1} (the policy may add "name"), then one query line
/// from hitf and one answer line from the policy per decision.
inline constexpr const char* kPolicyProtocol = "hitf-policy";
inline constexpr int kPolicyProtocolVersion = 1;

/// The running command. The constructor starts it (through /bin/sh -c, in its own process group,
/// stderr to the options' log file or to hitf's own stderr) and does the handshake; a command that
/// cannot start or fails the handshake is an InputError naming the command and what it printed.
/// Ask() never throws: a crash, a hang past the timeout, an over-long or unparseable line is a
/// failed reply, the process is stopped, and the next Ask starts it again (at most
/// `max_restarts` times in all; then every reply fails at once). One thread at a time.
/// A policy's stderr, read by a thread of its own into the log file while the file holds less than
/// `cap` bytes; past that one line says so and the rest is read and dropped, so a chatty or hostile
/// policy never fills the disk (and never blocks on a full pipe).
class StderrDrain {
 public:
  /// Takes both descriptors (the pipe's read end, the log file opened for appending).
  StderrDrain(int read_fd, int log_fd, size_t cap);
  ~StderrDrain();
  StderrDrain(const StderrDrain&) = delete;
  StderrDrain& operator=(const StderrDrain&) = delete;

 private:
  void Run(size_t cap);
  int read_fd_, log_fd_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

class PolicyProcess {
 public:
  explicit PolicyProcess(PolicyCommandOptions options);
  ~PolicyProcess();
  PolicyProcess(const PolicyProcess&) = delete;
  PolicyProcess& operator=(const PolicyProcess&) = delete;

  /// Sends one query line and reads one answer line (parsed as JSON, not yet checked).
  PolicyReply Ask(const nlohmann::json& query);
  /// What the policy called itself in the handshake (may be empty).
  const std::string& policy_name() const { return policy_name_; }
  /// Restarts so far (after crashes, hangs and garbage).
  int restarts() const { return restarts_; }

 private:
  /// Spawns the command and does the handshake; on failure returns the reason and leaves nothing running.
  std::string Start();
  /// Spawns the command with its stdin and stdout on a socket pair; on failure returns the reason.
  std::string Spawn();
  /// Sends the handshake and checks the reply (the policy's name from it); on failure returns the reason.
  std::string Handshake();
  /// Closes the pipe, gives the policy `grace_s` to exit, then kills its process group.
  void Stop(double grace_s);
  /// The exit status of a process that closed its end ("exited with status 3", "killed by signal 11").
  std::string ExitDescription();
  /// One line within `timeout_s`; "" in `error` when it came.
  std::string ReadLine(double timeout_s, std::string& error);
  bool WriteLine(const std::string& line, double timeout_s, std::string& error);

  PolicyCommandOptions options_;
  pid_t pid_ = -1;
  int fd_ = -1;
  std::unique_ptr<StderrDrain> stderr_drain_;
  std::string buffer_;
  std::string policy_name_;
  int restarts_ = 0;
  std::string dead_reason_;  // why no more restarts are made
};

}  // namespace hitf::reasoning::internal
