// End-to-end tests of the binary against careless and hostile input (issue 14): nothing a user
// had is deleted or overwritten, no crash or hang on absurd sizes and angles, corrupt files are
// refused in one line, usage errors exit 2 and input errors 1.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "eyelevel/image/io.h"
#include "eyelevel/ldi/ldi_io.h"
#include "eyelevel/tools/cli_test_support.h"

extern char** environ;

namespace eyelevel {
namespace {

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

class CliHardeningTest : public CliTest {
 protected:
  std::string Adapt(const std::string& rest) const {
    return "adapt " + Path("pano.png") + " --depth " + Path("depth.exr") + " " + rest;
  }

  // Builds s.ldi from the fixtures (exit 0 expected).
  void BuildLdi(const std::string& out = "s.ldi") {
    const RunResult r =
        RunEyelevel("ldi build " + Path("pano.png") + " --depth " + Path("depth.exr") +
                    " --capture-height-m 1.4 --inpaint "
                    "diffusion -o " +
                    Path(out));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }

  // Expects exit code `code` and exactly one line that starts with "eyelevel: " and contains
  // `message`.
  static void ExpectOneLine(const RunResult& r, int code, const std::string& message) {
    EXPECT_EQ(r.exit_code, code) << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << r.output;
    EXPECT_EQ(CountLines(r.output), 1) << r.output;
    EXPECT_EQ(r.output.rfind("eyelevel: ", 0), 0u) << r.output;
  }
};

TEST_F(CliHardeningTest, LdiBuildNeverDeletesAFolderThatIsNotAnLdi) {
  const fs::path app = dir_ / "webapp";
  fs::create_directory(app);
  WriteText(app / "manifest.json", R"({"name": "web app"})");
  WriteText(app / "index.html", "<html>mine</html>");
  const RunResult r = RunEyelevel("ldi build " + Path("pano.png") + " --depth " +
                                  Path("depth.exr") + " --inpaint diffusion -o " + app.string());
  ExpectOneLine(r, 1, "refusing to replace");
  EXPECT_EQ(ReadText(app / "index.html"), "<html>mine</html>");
  EXPECT_EQ(ReadText(app / "manifest.json"), R"({"name": "web app"})");
  // adapt refuses before any work (no log line before the error) and writes nothing.
  const RunResult adapt =
      RunEyelevel(Adapt("--shift-m 0.1 -o " + Path("o.png") + " --ldi-out " + app.string()));
  ExpectOneLine(adapt, 1, "refusing to replace");
  EXPECT_FALSE(fs::exists(Path("o.png")));
  EXPECT_EQ(ReadText(app / "index.html"), "<html>mine</html>");
}

TEST_F(CliHardeningTest, LdiRenderNeverWritesIntoItsOwnLdi) {
  BuildLdi();
  const std::string before = ReadText(dir_ / "s.ldi" / "layer0_labels.png");
  for (const std::string out : {"s.ldi/layer0_labels.png", "s.ldi/new.png"}) {
    const RunResult r =
        RunEyelevel("ldi render " + Path("s.ldi") + " --shift-m 0.2 -o " + Path(out));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_EQ(CountLines(r.output), 1) << r.output;
  }
  const RunResult sweep =
      RunEyelevel("ldi render " + Path("s.ldi") + " --sweep 1.5:1.6:0.1 -o " + Path("s.ldi/v"));
  EXPECT_EQ(sweep.exit_code, 1) << sweep.output;
  EXPECT_FALSE(fs::exists(dir_ / "s.ldi" / "v"));
  EXPECT_EQ(ReadText(dir_ / "s.ldi" / "layer0_labels.png"), before);
  EXPECT_EQ(
      RunEyelevel("ldi render " + Path("s.ldi") + " --shift-m 0.2 -o " + Path("ok.png")).exit_code,
      0);
}

TEST_F(CliHardeningTest, SigtermDuringLdiBuildKeepsTheOldLdiAndLeavesNoTemporary) {
  // A bigger panorama, so the build runs long enough to be interrupted while it writes.
  WriteRoom("big.png", "big_depth.exr", 1024, 512);
  BuildLdi();
  const int old_samples = static_cast<int>(LoadLdi(dir_ / "s.ldi").num_samples());
  std::vector<std::string> args = {
      EYELEVEL_BINARY,       "-q",        "ldi",       "build", Path("big.png"), "--depth",
      Path("big_depth.exr"), "--inpaint", "diffusion", "-o",    Path("s.ldi")};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, EYELEVEL_BINARY, nullptr, nullptr, argv.data(), environ), 0);
  const fs::path staging = dir_ / ("s.ldi.eyelevel-tmp" + std::to_string(pid));
  bool seen = false;
  for (int i = 0; i < 30000 && !seen; ++i) {  // At most 60 s.
    seen = fs::exists(staging / "layer0_color.exr");
    if (!seen) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(seen) << "the build never wrote its staging folder";
  if (WIFSIGNALED(status)) {
    EXPECT_EQ(WTERMSIG(status), SIGTERM);
    EXPECT_EQ(static_cast<int>(LoadLdi(dir_ / "s.ldi").num_samples()), old_samples);
  } else {
    EXPECT_EQ(WEXITSTATUS(status), 0);  // It finished first: the new LDI is complete.
    EXPECT_GT(static_cast<int>(LoadLdi(dir_ / "s.ldi").num_samples()), old_samples);
  }
  for (const auto& entry : fs::directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(name.find(".eyelevel-"), std::string::npos) << "left behind: " << name;
  }
}

TEST_F(CliHardeningTest, AbsurdAnglesAndSizesAreOneLineErrors) {
  BuildLdi();
  for (const std::string view : {"1e308,0,90,32x32", "nan,0,90,32x32", "0,1e308,90,32x32",
                                 "0,0,1e-400,32x32", "0,0,90,99999x99999", "0,0,90,0x5"}) {
    const RunResult r =
        RunEyelevel("ldi render " + Path("s.ldi") + " --shift-m 0.2 --perspective " + view +
                    " -o " + Path("o.png"));
    ExpectOneLine(r, 1, "perspective view");
    const RunResult a =
        RunEyelevel(Adapt("--shift-m 0.1 -o " + Path("a.png") + " --perspective " + view));
    ExpectOneLine(a, 1, "perspective view");
    EXPECT_FALSE(fs::exists(Path("a.png"))) << view << ": checked before any output is written";
  }
  for (const std::string size : {"100000x50000", "20000x10000", "2147483647x2"}) {
    ExpectOneLine(RunEyelevel(Adapt("--shift-m 0.1 -o " + Path("a.png") + " --size " + size)), 1,
                  "--size " + size);
    ExpectOneLine(RunEyelevel("synth --count 1 --size " + size + " -o " + Path("syn")), 1,
                  "--size");
  }
  ExpectOneLine(RunEyelevel("-j 10000 compare " + Path("pano.png") + " " + Path("pano.png")), 2,
                "--threads");
  ExpectOneLine(
      RunEyelevel("--max-pixels 100 compare " + Path("pano.png") + " " + Path("pano.png")), 1,
      "larger than the limit of 100 pixels");
  EXPECT_TRUE(fs::exists(Path("syn")) == false);
}

TEST_F(CliHardeningTest, ShiftsAndHeightsAreCheckedBeforeAnyWarning) {
  BuildLdi();
  for (const std::string shift : {"inf", "-inf", "nan", "1e308", "-1e308", "100", "5.01"}) {
    ExpectOneLine(RunEyelevel(Adapt("--shift-m " + shift + " -o " + Path("o.png"))), 1,
                  "eye shift");
    ExpectOneLine(
        RunEyelevel("ldi render " + Path("s.ldi") + " --shift-m " + shift + " -o " + Path("o.png")),
        1, "eye shift");
  }
  for (const std::string height : {"inf", "0", "-1", "1e308"}) {
    ExpectOneLine(RunEyelevel(Adapt("--capture-height-m " + height + " --eye-height-m 1.6 -o " +
                                    Path("o.png"))),
                  1, "--capture-height-m");
    ExpectOneLine(RunEyelevel("ldi build " + Path("pano.png") + " --depth " + Path("depth.exr") +
                              " --capture-height-m " + height + " -o " + Path("h.ldi")),
                  1, "--capture-height-m");
  }
  ExpectOneLine(
      RunEyelevel("ldi render " + Path("s.ldi") + " --sweep 1.4:7.0:0.5 -o " + Path("views")), 1,
      "eye shift");
  EXPECT_FALSE(fs::exists(Path("o.png")));
  EXPECT_FALSE(fs::exists(Path("h.ldi")));
  EXPECT_FALSE(fs::exists(Path("views")));
}

TEST_F(CliHardeningTest, LdiBuildAndExportNeverWriteOverTheirInputs) {
  BuildLdi();
  const std::string labels_before = ReadText(dir_ / "s.ldi" / "layer0_labels.png");
  ExpectOneLine(RunEyelevel("ldi build " + Path("s.ldi/layer0_labels.png") + " --depth " +
                            Path("s.ldi/layer0_depth.exr") + " -o " + Path("s.ldi")),
                1, "holds the input");
  EXPECT_EQ(ReadText(dir_ / "s.ldi" / "layer0_labels.png"), labels_before);
  ExpectOneLine(RunEyelevel("export " + Path("s.ldi") + " -o " + Path("s.ldi/x.glb")), 1,
                "inside the input folder");
  EXPECT_FALSE(fs::exists(dir_ / "s.ldi" / "x.glb"));
}

TEST_F(CliHardeningTest, FailedSynthAndEvalLeaveNoFolder) {
  for (const std::string bad : {"--aa 5", "--aa 0", "--ao-rays -1", "--count 10000000"}) {
    const RunResult r = RunEyelevel("synth --size 16x8 " + bad + " -o " + Path("data"));
    EXPECT_EQ(r.exit_code, 1) << bad << ": " << r.output;
    EXPECT_FALSE(fs::exists(Path("data"))) << bad;
  }
  ASSERT_EQ(RunEyelevel("synth --count 1 --size 32x16 -o " + Path("data")).exit_code, 0);
  for (const std::string bad : {"--ppd 0", "--ppd nan", "--shift-m nan", "--shift-m 0.33"}) {
    const RunResult r = RunEyelevel("eval " + Path("data") + " --methods identity " + bad + " -o " +
                                    Path("report"));
    EXPECT_EQ(r.exit_code, 1) << bad << ": " << r.output;
    EXPECT_FALSE(fs::exists(Path("report"))) << bad;
  }
}

TEST_F(CliHardeningTest, HugeHeaderIsRefusedBeforeDecoding) {
  // A 128x64 PNG whose IHDR claims 32768x16384.
  std::string bytes = ReadText(Path("pano.png"));
  const char huge[8] = {0, 0, char(0x80), 0, 0, 0, 0x40, 0};
  bytes.replace(16, 8, huge, 8);
  WriteText(Path("huge.png"), bytes);
  ExpectOneLine(RunEyelevel("compare " + Path("huge.png") + " " + Path("pano.png")), 1,
                "32768x16384 is larger than the limit");
}

TEST_F(CliHardeningTest, TruncatedInputsAreOneLineErrors) {
  ASSERT_EQ(RunEyelevel(Adapt("--shift-m 0 -o " + Path("full.jpg"))).exit_code, 0);
  for (const std::string name : {"full.jpg", "pano.png", "depth.exr"}) {
    const std::string bytes = ReadText(Path(name));
    const std::string cut = "cut_" + name;
    WriteText(Path(cut), bytes.substr(0, bytes.size() / 2));
    const bool is_depth = name == "depth.exr";
    const std::string args = is_depth ? "adapt " + Path("pano.png") + " --depth " + Path(cut)
                                      : "adapt " + Path(cut) + " --depth " + Path("depth.exr");
    const RunResult r = RunEyelevel(args + " --shift-m 0.1 -o " + Path("o.png"));
    ExpectOneLine(r, 1, cut);
    EXPECT_FALSE(fs::exists(Path("o.png")));
  }
}

TEST_F(CliHardeningTest, LabelsAreChecked) {
  const ImageU8 bad(128, 64, 1, 200);
  WriteLabels(Path("bad_labels.png"), bad);
  ExpectOneLine(RunEyelevel(Adapt("--labels " + Path("bad_labels.png") + " --shift-m 0.1 -o " +
                                  Path("o.png"))),
                1, "value 200");
  WriteLabels(Path("small_labels.png"), ImageU8(64, 32, 1, 3));
  const RunResult small = RunEyelevel(
      Adapt("--labels " + Path("small_labels.png") + " --shift-m 0.1 -o " + Path("o.png")));
  EXPECT_EQ(small.exit_code, 0) << small.output;
  EXPECT_NE(small.output.find("resized to the panorama's"), std::string::npos) << small.output;
  WriteLabels(Path("labels.png"), ImageU8(128, 64, 1, 3));
  const std::string before = ReadText(Path("labels.png"));
  ExpectOneLine(RunEyelevel(Adapt("--labels " + Path("labels.png") + " --labels-out " +
                                  Path("labels.png") + " --shift-m 0.1 -o " + Path("o2.png"))),
                1, "same file as input");
  EXPECT_EQ(ReadText(Path("labels.png")), before);
}

TEST_F(CliHardeningTest, FifoOutputIsRefusedAndSymlinkOutputKept) {
  ASSERT_EQ(mkfifo(Path("pipe.png").c_str(), 0600), 0);
  ExpectOneLine(RunEyelevel(Adapt("--shift-m 0.1 -o " + Path("pipe.png"))), 1, "a FIFO");
  EXPECT_TRUE(fs::is_fifo(Path("pipe.png")));
  WriteText(Path("target.png"), "old");
  fs::create_symlink(Path("target.png"), Path("link.png"));
  const RunResult r = RunEyelevel(Adapt("--shift-m 0.1 -o " + Path("link.png")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::is_symlink(Path("link.png")));
  EXPECT_EQ(ReadColor(Path("target.png")).rgb.width(), 128);
}

TEST_F(CliHardeningTest, UsageErrorsExitTwoAndGlobalOptionsGoAnywhere) {
  ExpectOneLine(RunEyelevel("compare " + Path("pano.png")), 2, "usage error");
  ExpectOneLine(RunEyelevel(Adapt("--shift-m 0.1 -o " + Path("o.png") + " --no-such-option")), 2,
                "--no-such-option");
  ExpectOneLine(RunEyelevel("serve " + Path("x") + " --port 70000"), 2, "--port");
  const RunResult after =
      RunEyelevel("compare " + Path("pano.png") + " " + Path("pano.png") + " -q --json -j 1");
  EXPECT_EQ(after.exit_code, 0) << after.output;
  EXPECT_EQ(RunEyelevel("--help").exit_code, 0);
  EXPECT_EQ(RunEyelevel("--version").exit_code, 0);
  ExpectOneLine(RunEyelevel("frobnicate"), 2, "usage error");
}

}  // namespace
}  // namespace eyelevel
