// Shared by the end-to-end tests of the `eyelevel` binary (include from *_test.cc files only):
// running the binary, and a fixture with a small panorama and its depth in a fresh folder.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "eyelevel/image/io.h"
#include "eyelevel/synth/analytic_room.h"
#include "eyelevel/util/temp_dir.h"

namespace eyelevel {
namespace fs = std::filesystem;

struct RunResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together.
};

inline RunResult RunEyelevel(const std::string& args) {
  const std::string command = std::string(EYELEVEL_BINARY) + " " + args + " 2>&1";
  RunResult result;
  FILE* pipe = popen(command.c_str(), "r");
  EXPECT_NE(pipe, nullptr);
  if (!pipe) return result;
  std::array<char, 4096> buffer;
  while (size_t n = fread(buffer.data(), 1, buffer.size(), pipe))
    result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

inline int CountLines(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += c == '\n';
  return lines;
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override { WriteRoom("pano.png", "depth.exr", 128, 64); }

  // Writes the analytic room seen from 1.4 m as a colour panorama and its depth.
  void WriteRoom(const std::string& color, const std::string& depth_name, int width,
                 int height) const {
    const AnalyticRoom room;
    ImageF rgb;
    DepthMap depth;
    room.Render(Eigen::Vector3d(0.3, 1.4, 0.4), width, height, &rgb, &depth, nullptr);
    WriteColor(Path(color), {rgb, ColorEncoding::kSrgb});
    WriteDepth(Path(depth_name), depth);
  }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  // Files in the test folder other than the fixtures.
  std::vector<std::string> ExtraFiles() const {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      const std::string name = entry.path().filename().string();
      if (!fixtures_.contains(name)) names.push_back(name);
    }
    return names;
  }

  // Runs an adapt that must fail with exactly one error line containing `message`, and must not
  // leave any file behind.
  void ExpectAdaptError(const std::string& args, const std::string& message) {
    const RunResult r = RunEyelevel("adapt " + args);
    EXPECT_NE(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << "output: " << r.output;
    EXPECT_EQ(CountLines(r.output), 1) << "output: " << r.output;
    EXPECT_EQ(r.output.rfind("eyelevel: error: ", 0), 0u) << r.output;
    EXPECT_TRUE(ExtraFiles().empty()) << "left behind: " << ExtraFiles().front();
  }

  TempDir temp_{"eyelevel_cli_"};
  const fs::path& dir_ = temp_.path();
  std::set<std::string> fixtures_ = {"pano.png", "depth.exr"};  // Inputs the test wrote.
};

}  // namespace eyelevel
