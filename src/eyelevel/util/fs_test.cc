#include "eyelevel/util/fs.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string>

#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/temp_files.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Each test gets its own fresh temporary folder, removed afterwards.
class FsTest : public ::testing::Test {
 protected:
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_ / "locked.txt", fs::perms::owner_all, ec);  // So it can be removed.
  }

  fs::path Path(const std::string& name) const { return temp_ / name; }
  std::set<std::string> Entries() const { return temp_.Entries(); }

  TempDir temp_{"eyelevel_fs_test_"};
  const fs::path& dir_ = temp_.path();
};

// A failure type distinct from eyelevel::Error, to check that the writer's exception propagates.
struct WriterFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

TEST(TrimCurveAfterStepTest, KeepsTheHeaderAndRowsUpToTheStep) {
  const TempDir dir;
  const std::filesystem::path csv = dir.path() / "val.csv";
  std::ofstream(csv) << "step,loss\n0,1.0\n250,0.5\n500,0.25\n750,0.2\n";
  TrimCurveAfterStep(csv, 500);
  std::ifstream in(csv);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text, "step,loss\n0,1.0\n250,0.5\n500,0.25\n");
  TrimCurveAfterStep(dir.path() / "missing.csv", 0);  // No file: nothing happens.
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "missing.csv"));
}

TEST(LowerExtensionTest, LowerCasesTheLastExtension) {
  EXPECT_EQ(LowerExtension("a/b/Photo.PNG"), ".png");
  EXPECT_EQ(LowerExtension("depth.Exr"), ".exr");
  EXPECT_EQ(LowerExtension("archive.tar.GZ"), ".gz");
  EXPECT_EQ(LowerExtension("x.jpeg"), ".jpeg");
  EXPECT_EQ(LowerExtension("noext"), "");
  EXPECT_EQ(LowerExtension("folder.d/noext"), "");
  EXPECT_EQ(LowerExtension(".hidden"), "");
  EXPECT_EQ(LowerExtension(""), "");
}

TEST_F(FsTest, WriteAtomicallyWritesThroughATemporaryInTheSameFolder) {
  const fs::path path = Path("out.png");
  fs::path seen_tmp;
  WriteAtomically(path, [&](const fs::path& tmp) {
    seen_tmp = tmp;
    EXPECT_FALSE(fs::exists(path)) << "the final file must not appear before the rename";
    WriteText(tmp, "hello");
  });
  EXPECT_EQ(ReadText(path), "hello");
  EXPECT_NE(seen_tmp, path);
  EXPECT_EQ(seen_tmp.parent_path(), path.parent_path());
  EXPECT_EQ(seen_tmp.extension(), ".png");  // Format-by-extension writers keep working.
  EXPECT_FALSE(fs::exists(seen_tmp));
  EXPECT_EQ(Entries(), std::set<std::string>{"out.png"});
}

TEST_F(FsTest, WriteAtomicallyUsesDistinctTemporaries) {
  fs::path first;
  fs::path second;
  WriteAtomically(Path("a.txt"), [&](const fs::path& tmp) {
    first = tmp;
    WriteText(tmp, "1");
  });
  WriteAtomically(Path("a.txt"), [&](const fs::path& tmp) {
    second = tmp;
    WriteText(tmp, "2");
  });
  EXPECT_NE(first, second);
  EXPECT_EQ(ReadText(Path("a.txt")), "2");
}

TEST_F(FsTest, WriteAtomicallyReplacesExistingFile) {
  const fs::path path = Path("out.txt");
  WriteText(path, "old");
  WriteAtomically(path, [](const fs::path& tmp) { WriteText(tmp, "new"); });
  EXPECT_EQ(ReadText(path), "new");
  EXPECT_EQ(Entries(), std::set<std::string>{"out.txt"});
}

TEST_F(FsTest, FailingWriterLeavesNoTemporaryAndNoOutput) {
  const fs::path path = Path("out.txt");
  fs::path seen_tmp;
  EXPECT_THROW(WriteAtomically(path,
                               [&](const fs::path& tmp) {
                                 seen_tmp = tmp;
                                 WriteText(tmp, "half-writ");
                                 throw WriterFailure("disk on fire");
                               }),
               WriterFailure);
  EXPECT_FALSE(seen_tmp.empty());
  EXPECT_FALSE(fs::exists(seen_tmp));
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(Entries().empty());
}

TEST_F(FsTest, FailingWriterDoesNotClobberExistingFile) {
  const fs::path path = Path("keep.txt");
  WriteText(path, "precious");
  try {
    WriteAtomically(path, [](const fs::path& tmp) {
      WriteText(tmp, "garbage");
      throw WriterFailure("encoder failed");
    });
    ADD_FAILURE() << "expected the writer's exception";
  } catch (const WriterFailure& e) {
    EXPECT_STREQ(e.what(), "encoder failed");
  }
  EXPECT_EQ(ReadText(path), "precious");
  EXPECT_EQ(Entries(), std::set<std::string>{"keep.txt"});
}

TEST_F(FsTest, WriterThatWritesNothingIsAnError) {
  const fs::path path = Path("never.txt");
  EXPECT_THAT(ErrorMessage([&] { WriteAtomically(path, [](const fs::path&) {}); }),
              HasSubstr(path.string()));
  EXPECT_TRUE(Entries().empty());
}

TEST_F(FsTest, WriteAtomicallyNeedsAnExistingFolder) {
  const fs::path path = Path("missing") / "out.txt";
  bool called = false;
  EXPECT_THAT(ErrorMessage([&] { WriteAtomically(path, [&](const fs::path&) { called = true; }); }),
              AllOf(HasSubstr(path.string()), HasSubstr("does not exist")));
  EXPECT_FALSE(called);
  EXPECT_TRUE(Entries().empty());
}

TEST_F(FsTest, WriteAtomicallyWithBareFileNameUsesCurrentFolder) {
  const fs::path old_cwd = fs::current_path();
  fs::current_path(dir_);
  WriteAtomically("bare.txt", [](const fs::path& tmp) { WriteText(tmp, "here"); });
  fs::current_path(old_cwd);
  EXPECT_EQ(ReadText(Path("bare.txt")), "here");
  EXPECT_EQ(Entries(), std::set<std::string>{"bare.txt"});
}

TEST_F(FsTest, CheckInputFileAcceptsReadableFile) {
  const fs::path path = Path("in.png");
  WriteText(path, "x");
  EXPECT_NO_THROW(CheckInputFile(path, "input panorama"));
}

TEST_F(FsTest, CheckInputFileRejectsMissingFileNamingItsRole) {
  const fs::path path = Path("nope.png");
  EXPECT_THAT(ErrorMessage([&] { CheckInputFile(path, "depth map"); }),
              AllOf(HasSubstr(path.string()), HasSubstr("depth map"), HasSubstr("does not exist")));
}

TEST_F(FsTest, CheckInputFileRejectsFolder) {
  EXPECT_THAT(ErrorMessage([&] { CheckInputFile(dir_, "input panorama"); }),
              AllOf(HasSubstr(dir_.string()), HasSubstr("not a file")));
}

TEST_F(FsTest, CheckInputFileRejectsUnreadableFile) {
  if (geteuid() == 0) GTEST_SKIP() << "root can read any file";
  const fs::path path = Path("locked.txt");
  WriteText(path, "secret");
  fs::permissions(path, fs::perms::none);
  EXPECT_THAT(ErrorMessage([&] { CheckInputFile(path, "label map"); }),
              AllOf(HasSubstr(path.string()), HasSubstr("not readable")));
}

TEST_F(FsTest, CheckOutputPathAcceptsNewFileInExistingFolder) {
  WriteText(Path("in.png"), "x");
  EXPECT_NO_THROW(CheckOutputPath(Path("out.png"), {Path("in.png")}));
  EXPECT_NO_THROW(CheckOutputPath(Path("out.png"), {}));
  EXPECT_NO_THROW(CheckOutputPath(Path("out.png"), {fs::path()}));  // Empty inputs are skipped.
}

TEST_F(FsTest, CheckOutputPathRejectsMissingFolder) {
  const fs::path path = Path("missing") / "out.png";
  EXPECT_THAT(ErrorMessage([&] { CheckOutputPath(path, {}); }),
              AllOf(HasSubstr(path.string()), HasSubstr("does not exist")));
}

TEST_F(FsTest, CheckOutputPathRejectsOverwritingAnInput) {
  const fs::path input = Path("in.png");
  WriteText(input, "x");
  EXPECT_THAT(ErrorMessage([&] {
                CheckOutputPath(input, {Path("other.png"), input});
              }),
              AllOf(HasSubstr(input.string()), HasSubstr("same file")));
  // Another spelling of the same file, and a symbolic link to it.
  const fs::path spelled = dir_ / "." / "in.png";
  EXPECT_THAT(ErrorMessage([&] { CheckOutputPath(spelled, {input}); }), HasSubstr("same file"));
  fs::create_symlink(input, Path("link.png"));
  EXPECT_THAT(ErrorMessage([&] { CheckOutputPath(Path("link.png"), {input}); }),
              HasSubstr("same file"));
  EXPECT_EQ(ReadText(input), "x");
}

TEST_F(FsTest, CheckOutputPathRejectsSameNotYetExistingPath) {
  const fs::path path = Path("future.png");
  EXPECT_THAT(ErrorMessage([&] { CheckOutputPath(path, {dir_ / "sub" / ".." / "future.png"}); }),
              HasSubstr("same file"));
}

// The id of a process that has exited (a child that was waited for), for stale temporaries.
int DeadPid() {
  const pid_t child = fork();
  if (child == 0) _exit(0);
  int status = 0;
  waitpid(child, &status, 0);
  return child;
}

TEST_F(FsTest, WriteAtomicallyReplacesTheTargetOfASymlinkAndKeepsTheLink) {
  WriteText(Path("real.txt"), "old");
  fs::create_symlink(Path("real.txt"), Path("link.txt"));
  WriteAtomically(Path("link.txt"), [](const fs::path& tmp) { WriteText(tmp, "new"); });
  EXPECT_TRUE(fs::is_symlink(Path("link.txt")));
  EXPECT_EQ(ReadText(Path("real.txt")), "new");
  EXPECT_EQ(Entries(), (std::set<std::string>{"real.txt", "link.txt"}));
}

TEST_F(FsTest, WriteAtomicallyRefusesAFifoAndAFolder) {
  ASSERT_EQ(mkfifo(Path("pipe").c_str(), 0600), 0);
  fs::create_directory(Path("folder.png"));
  bool called = false;
  EXPECT_THAT(
      ErrorMessage([&] { WriteAtomically(Path("pipe"), [&](const fs::path&) { called = true; }); }),
      AllOf(HasSubstr("pipe"), HasSubstr("a FIFO")));
  EXPECT_THAT(ErrorMessage([&] {
                WriteAtomically(Path("folder.png"), [&](const fs::path&) { called = true; });
              }),
              HasSubstr("a folder"));
  EXPECT_FALSE(called);
  EXPECT_TRUE(fs::is_fifo(Path("pipe")));
}

TEST_F(FsTest, CheckOutputPathRefusesFifosAndPathsInsideInputFolders) {
  ASSERT_EQ(mkfifo(Path("pipe.png").c_str(), 0600), 0);
  EXPECT_THAT(ErrorMessage([&] { CheckOutputPath(Path("pipe.png"), {}); }), HasSubstr("a FIFO"));
  fs::create_directory(Path("scene.ldi"));
  WriteText(Path("scene.ldi") / "layer0_labels.png", "x");
  EXPECT_THAT(ErrorMessage([&] {
                CheckOutputPath(Path("scene.ldi") / "layer0_labels.png", {Path("scene.ldi")});
              }),
              HasSubstr("inside the input folder"));
  EXPECT_THAT(
      ErrorMessage([&] { CheckOutputPath(Path("scene.ldi") / "new.png", {Path("scene.ldi")}); }),
      HasSubstr("inside the input folder"));
  EXPECT_THAT(ErrorMessage([&] {
                CheckOutputPath(dir_ / "." / "scene.ldi" / "sub", {Path("scene.ldi") / ""},
                                OutputKind::kFolder);
              }),
              HasSubstr("inside the input folder"));
  EXPECT_NO_THROW(CheckOutputPath(Path("scene.ldi2.png"), {Path("scene.ldi")}));
  EXPECT_THAT(ErrorMessage([&] { CheckOutputPath(Path("pipe.png"), {}, OutputKind::kFolder); }),
              HasSubstr("a FIFO"));
}

TEST_F(FsTest, StaleTemporariesOfDeadProcessesAreRemovedLiveOnesKept) {
  const int dead = DeadPid();
  const std::string stale = ".out.eyelevel-tmp" + std::to_string(dead) + "-0.png";
  const std::string live = ".out.eyelevel-tmp1-0.png";                    // pid 1 always exists.
  const std::string user = ".notes.tmp" + std::to_string(dead) + ".png";  // Not our name.
  WriteText(Path(stale), "half");
  WriteText(Path(live), "busy");
  WriteText(Path(user), "mine");
  fs::create_directory(Path("a.ldi.eyelevel-tmp" + std::to_string(dead)));
  WriteAtomically(Path("out.png"), [](const fs::path& tmp) { WriteText(tmp, "png"); });
  EXPECT_EQ(Entries(), (std::set<std::string>{"out.png", live, user}));
}

TEST_F(FsTest, ReplaceFolderAtomicallyAsksBeforeReplacing) {
  fs::create_directory(Path("app"));
  WriteText(Path("app") / "manifest.json", "{\"name\": \"web app\"}");
  bool written = false;
  EXPECT_THAT(ErrorMessage([&] {
                ReplaceFolderAtomically(
                    Path("app"), [](const fs::path&) { throw Error("not ours"); },
                    [&](StagingFolder&) { written = true; });
              }),
              HasSubstr("not ours"));
  EXPECT_FALSE(written);
  EXPECT_EQ(ReadText(Path("app") / "manifest.json"), "{\"name\": \"web app\"}");
  WriteText(Path("file"), "x");
  fs::create_directory_symlink(Path("app"), Path("link"));
  const auto keep = [](const fs::path&) {};
  const auto write = [](StagingFolder& s) { WriteText(s.File("a.txt"), "a"); };
  EXPECT_THAT(ErrorMessage([&] { ReplaceFolderAtomically(Path("file"), keep, write); }),
              HasSubstr("a file"));
  EXPECT_THAT(ErrorMessage([&] { ReplaceFolderAtomically(Path("link"), keep, write); }),
              HasSubstr("symbolic link"));
  EXPECT_EQ(Entries(), (std::set<std::string>{"app", "file", "link"}));
}

TEST_F(FsTest, ReplaceFolderAtomicallyReplacesAndLeavesNothingBehind) {
  const auto ok = [](const fs::path&) {};
  ReplaceFolderAtomically(Path("out.ldi"), ok,
                          [](StagingFolder& s) { WriteText(s.File("one.txt"), "1"); });
  ReplaceFolderAtomically(Path("out.ldi"), ok,
                          [](StagingFolder& s) { WriteText(s.File("two.txt"), "2"); });
  EXPECT_EQ(Entries(), std::set<std::string>{"out.ldi"});
  EXPECT_FALSE(fs::exists(Path("out.ldi") / "one.txt"));
  EXPECT_EQ(ReadText(Path("out.ldi") / "two.txt"), "2");
  // A failing writer leaves the old folder as it was.
  EXPECT_THROW(ReplaceFolderAtomically(Path("out.ldi"), ok,
                                       [](StagingFolder& s) {
                                         WriteText(s.File("three.txt"), "3");
                                         throw WriterFailure("disk full");
                                       }),
               WriterFailure);
  EXPECT_EQ(Entries(), std::set<std::string>{"out.ldi"});
  EXPECT_EQ(ReadText(Path("out.ldi") / "two.txt"), "2");
}

TEST_F(FsTest, ReplaceFolderAtomicallyRestoresAFolderAKilledRunMovedAside) {
  // A run killed between its two renames left only NAME.eyelevel-old<pid>.
  const int dead = DeadPid();
  const fs::path aside = Path("scene.ldi.eyelevel-old" + std::to_string(dead));
  fs::create_directory(aside);
  WriteText(aside / "keep.txt", "old");
  bool asked = false;
  ReplaceFolderAtomically(
      Path("scene.ldi"), [&](const fs::path& p) { asked = fs::exists(p / "keep.txt"); },
      [](StagingFolder& s) { WriteText(s.File("new.txt"), "new"); });
  EXPECT_TRUE(asked) << "the restored folder is the one asked about";
  EXPECT_EQ(Entries(), std::set<std::string>{"scene.ldi"});
  EXPECT_EQ(ReadText(Path("scene.ldi") / "new.txt"), "new");
}

TEST_F(FsTest, ASignalRemovesRegisteredTemporaries) {
  const fs::path file = Path("half.png");
  const fs::path folder = Path("half.ldi");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    InstallTempCleanupOnSignals();
    const ScopedTempPath f(file, false);
    WriteText(file, "half");
    fs::create_directory(folder);
    const ScopedTempPath d(folder, true);
    const ScopedTempPath inner(folder / "layer0.exr", false);
    WriteText(folder / "layer0.exr", "x");
    raise(SIGTERM);
    _exit(0);  // Not reached: the handler re-raises with the default action.
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << status;
  EXPECT_TRUE(Entries().empty()) << *Entries().begin();
}

TEST(TempOwnerPidTest, ReadsThePidAfterTheMarker) {
  EXPECT_EQ(TempOwnerPid(".a.eyelevel-tmp123-4.png", ".eyelevel-tmp"), 123);
  EXPECT_EQ(TempOwnerPid("a.ldi.eyelevel-tmp77", ".eyelevel-tmp"), 77);
  EXPECT_EQ(TempOwnerPid("a.ldi.eyelevel-tmpx", ".eyelevel-tmp"), 0);
  EXPECT_EQ(TempOwnerPid("a.ldi.eyelevel-tmp12x", ".eyelevel-tmp"), 0);
  EXPECT_EQ(TempOwnerPid("plain.png", ".eyelevel-tmp"), 0);
  EXPECT_EQ(TempOwnerPid("a.eyelevel-tmp99999999999", ".eyelevel-tmp"), 0);
}

}  // namespace
}  // namespace eyelevel
