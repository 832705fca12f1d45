// The output-folder rules: staging and commit, the marker that says what may be replaced, the
// lock against a second writer, inputs inside the output, and copies that follow no links.
#include <sys/file.h>
#include <fcntl.h>
#include <unistd.h>

#include <cctype>
#include <fstream>

#include <gtest/gtest.h>

#include "common/common.h"
#include "common/output_folder.h"

namespace hitf {
namespace {

std::filesystem::path FreshRoot(const std::string& name) {
  const auto root = std::filesystem::temp_directory_path() / ("hitf_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(root);
  std::filesystem::create_directories(root);
  return root;
}

TEST(StagedFolder, ReplacesOnCommitAndLeavesThePreviousFolderOnFailure) {
  const auto root = std::filesystem::temp_directory_path() / ("hitf_staged_" + std::to_string(::getpid()));
  std::filesystem::remove_all(root);
  const auto out = root / "results";
  {
    StagedFolder first(out, "test-kind");
    std::ofstream(first.path() / "test-kind") << "first";
    EXPECT_FALSE(std::filesystem::exists(out)) << "nothing appears before the commit";
    first.Commit();
  }
  ASSERT_TRUE(std::filesystem::exists(out / "test-kind"));
  const mode_t mask = ::umask(022);
  ::umask(mask);
  EXPECT_EQ(static_cast<unsigned>(std::filesystem::status(out).permissions()), 0777u & ~unsigned(mask))
      << "the results folder gets a new folder's permissions, not a temporary folder's 0700";
  {
    StagedFolder failed(out, "test-kind");
    std::ofstream(failed.path() / "test-kind") << "second";
    std::ofstream(failed.path() / "half_written.csv") << "x";
    // destroyed without Commit(): a failed run
  }
  std::ifstream kept(out / "test-kind");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(kept), {}), "first");
  EXPECT_FALSE(std::filesystem::exists(out / "half_written.csv"));
  {
    StagedFolder second(out / "", "test-kind");  // a trailing separator names the same folder
    std::ofstream(second.path() / "test-kind") << "second";
    second.Commit();
  }
  std::ifstream replaced(out / "test-kind");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(replaced), {}), "second");
  size_t entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(root)) entries += e.path().filename() != "results" && e.path().filename() != ".results.lock";
  EXPECT_EQ(entries, 0u) << "no staging folder is left beside the results (only the lock file, which stays)";
  // a staging folder left by a process of this host that is gone (killed) is swept away; a live
  // one (this process's own) is not
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  std::string host_name;
  for (char c : std::string(host)) host_name += (std::isalnum(static_cast<unsigned char>(c)) || c == '-') ? c : '_';
  const auto abandoned = root / (".results.partial-" + host_name + "-999999999-abcdef");
  const auto live = root / (".results.partial-" + host_name + "-" + std::to_string(getpid()) + "-abcdef");
  std::filesystem::create_directories(abandoned);
  std::filesystem::create_directories(live);
  {
    StagedFolder third(out, "test-kind");
    EXPECT_FALSE(std::filesystem::exists(abandoned));
    EXPECT_TRUE(std::filesystem::exists(live));
    EXPECT_NE(third.path(), live) << "every run stages into a fresh folder";
  }
  std::filesystem::remove_all(live);
  // a folder that is not this tool's output is never replaced
  std::filesystem::create_directories(root / "mine");
  std::ofstream(root / "mine" / "thesis.tex") << "precious";
  EXPECT_THROW(StagedFolder(root / "mine", "test-kind"), InputError);
  EXPECT_TRUE(std::filesystem::exists(root / "mine" / "thesis.tex"));
  std::filesystem::remove_all(root);
}

TEST(StagedFolder, OnlyAFolderMarkedAsTheSameKindIsReplaced) {
  const auto root = FreshRoot("marker");
  // a file named like a results file does not make a folder hitf's (it used to: any run.json)
  std::filesystem::create_directories(root / "looks_like_results");
  std::ofstream(root / "looks_like_results" / "run.json") << "{}";
  std::ofstream(root / "looks_like_results" / "notes.txt") << "mine";
  try {
    StagedFolder s(root / "looks_like_results", "ablation");
    FAIL() << "a folder without the marker was taken for results";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(kOutputMarkerFile), std::string::npos) << e.what();
  }
  EXPECT_TRUE(std::filesystem::exists(root / "looks_like_results" / "notes.txt"));
  // a folder of another kind of output is refused too
  {
    StagedFolder render(root / "render_out", "render");
    render.Commit();
  }
  EXPECT_EQ(OutputKindOf(root / "render_out"), "render");
  try {
    StagedFolder s(root / "render_out", "ablation");
    FAIL() << "an ablation replaced a render's folder";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("hitf render"), std::string::npos) << e.what();
  }
  // a marker that is a link, or not hitf's, does not count
  std::filesystem::create_directories(root / "linked");
  std::ofstream(root / "elsewhere.json") << R"({"tool": "hitf", "kind": "ablation"})";
  std::filesystem::create_symlink(root / "elsewhere.json", root / "linked" / kOutputMarkerFile);
  EXPECT_EQ(OutputKindOf(root / "linked"), "");
  EXPECT_THROW(StagedFolder(root / "linked", "ablation"), InputError);
  // --out itself a link is refused (the link would be replaced, not what it names)
  std::filesystem::create_symlink(root / "render_out", root / "out_link");
  EXPECT_THROW(StagedFolder(root / "out_link", "render"), InputError);
  std::filesystem::remove_all(root);
}

TEST(StagedFolder, ASecondWriterOfTheSameFolderFailsAtOnce) {
  const auto root = FreshRoot("lock");
  // another process's lock, as a second hitf would hold it (flock on its own open file)
  const int fd = ::open((root / ".results.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  EXPECT_THROW(StagedFolder(root / "results", "test-kind"), BusyError);
  EXPECT_FALSE(std::filesystem::exists(root / "results"));
  ::close(fd);
  // once it is released, the folder can be written; one process may hold it twice (a command that
  // locks --out at the start and stages it at the end)
  const OutputLock whole_run(root / "results", "results");
  StagedFolder staged(root / "results", "test-kind");
  staged.Commit();
  EXPECT_TRUE(std::filesystem::exists(root / "results" / kOutputMarkerFile));
  std::filesystem::remove_all(root);
}

TEST(OutputRules, InputsInsideTheOutputAreRefusedAndCopiesFollowNoLinks) {
  const auto root = FreshRoot("rules");
  std::filesystem::create_directories(root / "rd");
  std::ofstream(root / "rd" / "myscene.json") << "{}";
  EXPECT_TRUE(IsInside(root / "rd" / "myscene.json", root / "rd"));
  EXPECT_TRUE(IsInside(root / "rd" / ".." / "rd", root / "rd"));
  EXPECT_FALSE(IsInside(root / "rdx", root / "rd"));
  EXPECT_FALSE(IsInside("", root / "rd"));
  try {
    RefuseInputsInside({{"--users", root / "nowhere"}, {"--scene", root / "rd" / "myscene.json"}}, root / "rd");
    FAIL() << "an input inside the output folder was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "--scene");
  }
  EXPECT_NO_THROW(RefuseInputsInside({{"--scene", root / "rd" / "myscene.json"}}, root / "other"));
  // a copy brings in no link: a link anywhere in the tree is an error naming it
  std::filesystem::create_directories(root / "shard" / "stores");
  std::ofstream(root / "shard" / "stores" / "a.db") << "a";
  CopyWithoutLinks(root / "shard" / "stores", root / "merged" / "stores");
  EXPECT_TRUE(std::filesystem::exists(root / "merged" / "stores" / "a.db"));
  std::ofstream(root / "secret") << "secret";
  std::filesystem::create_symlink(root / "secret", root / "shard" / "stores" / "b.db");
  EXPECT_THROW(CopyWithoutLinks(root / "shard" / "stores", root / "merged2" / "stores"), InputError);
  EXPECT_FALSE(std::filesystem::exists(root / "merged2" / "stores" / "b.db"));
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace hitf
