#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>

#include <cstdio>
#include <dirent.h>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "common/output_folder.h"
#include "app/app.h"
#include "app/internal/args.h"
#include "app/internal/commands.h"
#include "common/common.h"

namespace hitf::app {
namespace {

struct Subcommand {
  const char* name;
  const char* summary;
  int (*run)(int, char**, int);
};

// the one table of subcommands
constexpr Subcommand kSubcommands[] = {
    {"render", "render a camera of a scene to RGB, depth, segmentation and camera files", RenderCommand},
    {"objects", "list the object library with its attributes", ObjectsCommand},
    {"scenes", "list the shipped scenes", ScenesCommand},
    {"db", "inspect and manage the per-user store (users, history, freq, forget, export)", DbCommand},
    {"place", "decide where a new object goes (JSON queries in, JSON answers out)", PlaceCommand},
    {"ablation", "run the S1/S2/S3 ablation over the scripted episodes (the main job)", AblationCommand},
    {"merge", "combine the results folders of an ablation's shards (--shard K/N) into one", MergeCommand},
    {"compare", "compare two results folders of one grid: paired differences, clustered CIs, p-values, runs needed", CompareCommand},
    {"dataset", "render randomized desks with YOLO / COCO labels and the embedded CNN's training crops", DatasetCommand},
    {"perceive", "one look at a desk: what the perception backend detects, beside the ground truth", PerceiveCommand},
    {"perception-eval", "the recognition study: precision, recall, attributes, position error, bright vs dim", PerceptionEvalCommand},
    {"enroll", "enroll a person's face templates in a store (only with their biometric consent)", EnrollCommand},
    {"face-dataset", "render faces of synthetic identities: the embedded identity models' training data", FaceDatasetCommand},
    {"identity-eval", "the identity study: FAR, FRR, switch delay and ROC per lighting, through the vote", IdentityEvalCommand},
    {"pick-place", "one pick-and-place by the arm (or the kinematic executor), with its outcome and an optional video", PickPlaceCommand},
    {"calibrate", "fit the desk camera's pose to the robot base from a marker on the gripper (Umeyama)", CalibrateCommand},
    {"arm-eval", "the arm study: pick-and-place of every object at random free targets over the whole desk, clear and cluttered", ArmEvalCommand},
    {"textbench", "score a reasoner on the text benchmark (per split and kind, beside majority and random)", TextBenchCommand},
};

void PrintHelp() {
  std::cout << "hitf " << ToolVersion() << " (" << GitRevision() << "): HITF-Sim, a headless MuJoCo harness for\n"
            << "identity-conditioned, preference-aware desk tidying.\n\n"
            << "usage: hitf SUBCOMMAND [OPTIONS]    (hitf SUBCOMMAND --help for its options)\n\nsubcommands:\n";
  for (const auto& s : kSubcommands) {
    std::string name = s.name;
    std::cout << "  " << name << std::string(name.size() < 17 ? 17 - name.size() : 1, ' ') << s.summary << "\n";
  }
  std::cout << "\nenvironment: HITF_GL=auto|egl|osmesa|none (GL backend), HITF_DATA_DIR (shipped data folder),\n             HITF_LLM_API_KEY or OPENAI_API_KEY (openai reasoner), WNSEARCHDIR (WordNet dict folder)\n";
}

// the processes this one's threads are the parent of (/proc/self/task/*/children)
std::vector<pid_t> ChildProcesses() {
  std::vector<pid_t> children;
  DIR* tasks = opendir("/proc/self/task");
  if (!tasks) return children;
  while (const dirent* t = readdir(tasks)) {
    if (t->d_name[0] == '.') continue;
    std::ifstream in(std::string("/proc/self/task/") + t->d_name + "/children");
    for (long pid; in >> pid;) children.push_back(pid_t(pid));
  }
  closedir(tasks);
  return children;
}

// Orphans of the processes hitf starts (a policy's `setsid` child, whose parent has exited) are
// reparented to hitf, not to init, while a subcommand runs, and killed when it ends: nothing hitf
// started outlives it. Every child hitf waits for itself (workers, policies, plotters) is gone by then.
struct OrphanReaper {
  OrphanReaper() { prctl(PR_SET_CHILD_SUBREAPER, 1); }
  ~OrphanReaper() {
    for (int round = 0; round < 3; ++round) {
      const std::vector<pid_t> left = ChildProcesses();
      if (left.empty()) return;
      for (pid_t pid : left) kill(pid, SIGKILL);
      for (pid_t pid : left) waitpid(pid, nullptr, 0);
    }
  }
};

}  // namespace

int RunCli(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" || std::string(argv[1]) == "help") {
    PrintHelp();
    return argc < 2 ? 2 : 0;
  }
  if (std::string(argv[1]) == "--version") {
    std::cout << "hitf " << ToolVersion() << " (" << GitRevision() << ")\n";
    return 0;
  }
  const std::string name = argv[1];
  for (const auto& s : kSubcommands) {
    if (name != s.name) continue;
    const OrphanReaper reaper;
    try {
      return s.run(argc, argv, 2);
    } catch (const UsageError& e) {
      std::cerr << "hitf " << name << ": " << OneLine(e.what()) << "\n";
      return 2;
    } catch (const InputError& e) {
      std::cerr << "hitf " << name << ": " << OneLine(e.what()) << "\n";
      return 2;
    } catch (const BusyError& e) {
      std::cerr << "hitf " << name << ": busy: " << OneLine(e.what()) << "\n";
      return 5;
    } catch (const std::exception& e) {
      std::cerr << "hitf " << name << ": error: " << OneLine(e.what()) << "\n";
      return 1;
    }
  }
  std::cerr << "hitf: unknown subcommand '" << name << "' (see hitf --help)\n";
  return 2;
}

}  // namespace hitf::app
