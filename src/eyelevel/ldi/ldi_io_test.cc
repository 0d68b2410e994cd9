#include "eyelevel/ldi/ldi_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "eyelevel/inpaint/diffusion.h"
#include "eyelevel/ldi/builder.h"
#include "eyelevel/ldi/test_scene.h"
#include "eyelevel/render/ldi_render.h"
#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

Ldi BuildTwoPlaneLdi() {
  const testing::TwoPlaneView view = testing::RenderTwoPlanes(1.5, 256, 128);
  const auto inpainter = MakeDiffusionInpainter({});
  return BuildLdi({view.rgb, ColorEncoding::kSrgb}, view.depth, &view.labels, nullptr, *inpainter,
                  {});
}

TEST(LdiIoTest, SaveLoadRenderGivesIdenticalPixels) {
  const Ldi ldi = BuildTwoPlaneLdi();
  ASSERT_GE(ldi.num_layers(), 2);
  TempDir dir;
  LdiMetadata meta;
  meta.source = "two-planes";
  meta.capture_height_m = 1.5;
  meta.inpainter = "diffusion";
  meta.max_shift_m = 0.5;
  SaveLdi(dir / "scene.ldi", ldi, meta);
  LdiMetadata loaded_meta;
  const Ldi loaded = LoadLdi(dir / "scene.ldi", &loaded_meta);
  EXPECT_EQ(loaded_meta.source, "two-planes");
  ASSERT_TRUE(loaded_meta.capture_height_m.has_value());
  EXPECT_EQ(*loaded_meta.capture_height_m, 1.5);
  EXPECT_EQ(loaded_meta.inpainter, "diffusion");

  ASSERT_EQ(loaded.num_samples(), ldi.num_samples());
  ASSERT_EQ(loaded.num_layers(), ldi.num_layers());
  for (size_t i = 0; i < ldi.num_samples(); ++i) {
    const LdiSample &a = ldi.sample(i), &b = loaded.sample(i);
    ASSERT_EQ(a.x, b.x);
    ASSERT_EQ(a.y, b.y);
    ASSERT_EQ(a.layer, b.layer);
    ASSERT_EQ(a.label, b.label);
    ASSERT_EQ(std::memcmp(a.rgb.data(), b.rgb.data(), sizeof(a.rgb)), 0) << i;
    ASSERT_EQ(std::memcmp(&a.depth_m, &b.depth_m, sizeof(float)), 0) << i;
    ASSERT_EQ(a.link, b.link) << i;
    ASSERT_EQ(a.matte, b.matte) << i;
  }
  for (const double dy : {-0.3, 0.2}) {
    LdiRenderOptions options;
    options.shift_m = dy;
    const LdiRenderResult ra = RenderLdi(ldi, options), rb = RenderLdi(loaded, options);
    ASSERT_EQ(ra.color.values().size(), rb.color.values().size());
    EXPECT_EQ(std::memcmp(ra.color.data(), rb.color.data(), ra.color.values().size() * 4), 0);
    EXPECT_EQ(std::memcmp(ra.depth.data(), rb.depth.data(), ra.depth.values().size() * 4), 0);
  }
  // Saving again replaces the LDI folder.
  SaveLdi(dir / "scene.ldi", loaded, meta);
  EXPECT_EQ(LoadLdi(dir / "scene.ldi").num_samples(), ldi.num_samples());
}

TEST(LdiIoTest, ClearErrorsOnBadFolders) {
  TempDir dir;
  EXPECT_NE(ErrorMessage([&] { LoadLdi(dir / "missing.ldi"); }).find("no manifest.json"),
            std::string::npos);
  const Ldi ldi = Ldi::FromImage(ImageF(8, 4, 3, 0.5f), ColorEncoding::kSrgb,
                                 DepthMap(8, 4, 1, 2.0f), LabelMap());
  SaveLdi(dir / "a.ldi", ldi, {});
  // Unknown version.
  {
    std::ifstream in(dir / "a.ldi" / "manifest.json");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = text.find("\"version\": 1");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 12, "\"version\": 9");
    std::ofstream(dir / "a.ldi" / "manifest.json") << text;
  }
  EXPECT_NE(ErrorMessage([&] { LoadLdi(dir / "a.ldi"); }).find("version 9 is not supported"),
            std::string::npos);
  // Missing layer file.
  SaveLdi(dir / "b.ldi", ldi, {});
  std::filesystem::remove(dir / "b.ldi" / "layer0_links.png");
  EXPECT_NE(ErrorMessage([&] { LoadLdi(dir / "b.ldi"); }).find("layer0_links.png"),
            std::string::npos);
  // Never replaces a folder that is not an LDI.
  std::filesystem::create_directory(dir / "photos");
  EXPECT_NE(ErrorMessage([&] { SaveLdi(dir / "photos", ldi, {}); }).find("not an LDI folder"),
            std::string::npos);
  EXPECT_EQ(dir.Entries().size(), 3u);  // a.ldi, b.ldi, photos: no temporary folder left.
}

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

Ldi SmallLdi() {
  return Ldi::FromImage(ImageF(8, 4, 3, 0.5f), ColorEncoding::kSrgb, DepthMap(8, 4, 1, 2.0f),
                        LabelMap());
}

// Saves a small LDI to `folder`, applies `edit` to its manifest and writes it back.
void SaveWithManifest(const fs::path& folder, const std::function<void(nlohmann::json&)>& edit) {
  fs::remove_all(folder);
  LdiMetadata meta;
  meta.capture_height_m = 1.4;
  SaveLdi(folder, SmallLdi(), meta);
  nlohmann::json manifest;
  {
    std::ifstream in(folder / "manifest.json");
    manifest = nlohmann::json::parse(in);
  }
  edit(manifest);
  std::ofstream(folder / "manifest.json") << manifest.dump(2);
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(LdiIoTest, NeverReplacesAFolderThatOnlyHasAManifestJson) {
  TempDir dir;
  const fs::path app = dir / "webapp";
  fs::create_directory(app);
  std::ofstream(app / "manifest.json") << R"({"name": "my web app", "icons": []})";
  std::ofstream(app / "index.html") << "<html></html>";
  EXPECT_THAT(ErrorMessage([&] { SaveLdi(app, SmallLdi(), {}); }),
              AllOf(HasSubstr("refusing to replace"), HasSubstr("not an EyeLevel LDI")));
  EXPECT_EQ(ReadText(app / "index.html"), "<html></html>");
  EXPECT_EQ(dir.Entries(), std::set<std::string>{"webapp"});
}

TEST(LdiIoTest, NeverReplacesAnLdiThatHoldsOtherFiles) {
  TempDir dir;
  SaveLdi(dir / "s.ldi", SmallLdi(), {});
  std::ofstream(dir / "s.ldi" / "notes.txt") << "my notes";
  EXPECT_THAT(ErrorMessage([&] { SaveLdi(dir / "s.ldi", SmallLdi(), {}); }),
              AllOf(HasSubstr("notes.txt"), HasSubstr("not part of the LDI")));
  EXPECT_EQ(ReadText(dir / "s.ldi" / "notes.txt"), "my notes");
}

TEST(LdiIoTest, ManifestMayOnlyNameFilesInsideTheFolder) {
  TempDir dir;
  for (const std::string name :
       {"/etc/passwd", "../a.ldi/layer0_color.exr", "..", "", "sub/x.png"}) {
    SaveWithManifest(dir / "a.ldi", [&](nlohmann::json& m) { m["layers"][0]["labels"] = name; });
    EXPECT_THAT(ErrorMessage([&] { LoadLdi(dir / "a.ldi"); }),
                HasSubstr("not a file name inside the LDI folder"))
        << name;
  }
  SaveWithManifest(dir / "a.ldi", [&](nlohmann::json& m) { m["layers"][0]["labels"] = 7; });
  EXPECT_THAT(ErrorMessage([&] { LoadLdi(dir / "a.ldi"); }), HasSubstr("has no labels file name"));
}

TEST(LdiIoTest, ManifestNumbersAreChecked) {
  TempDir dir;
  const fs::path ldi = dir / "a.ldi";
  const std::vector<std::pair<std::function<void(nlohmann::json&)>, std::string>> cases = {
      {[](nlohmann::json& m) { m["version"] = 1.5; }, "version 1.5 is not supported"},
      {[](nlohmann::json& m) { m["version"] = "1"; }, "is not supported"},
      {[](nlohmann::json& m) { m["capture_height_m"] = -1.4; }, "\"capture_height_m\" must be"},
      {[](nlohmann::json& m) { m["capture_height_m"] = "tall"; }, "\"capture_height_m\" must be"},
      {[](nlohmann::json& m) { m["max_shift_m"] = -0.5; }, "\"max_shift_m\" must be"},
      {[](nlohmann::json& m) { m["width"] = 8.5; }, "\"width\" must be an integer"},
      {[](nlohmann::json& m) { m["width"] = -8; }, "out of range"},
      {[](nlohmann::json& m) {
         m["width"] = 65536;
         m["height"] = 32768;
       },
       "larger than the limit"},
      {[](nlohmann::json& m) { m["height"] = 5; }, "must be 2:1"},
      {[](nlohmann::json& m) { m["layers"] = nlohmann::json::array(); }, "needs 1 to 255 layers"},
      {[](nlohmann::json& m) { m.erase("encoding"); }, "missing field \"encoding\""},
      {[](nlohmann::json& m) { m = nlohmann::json::array(); }, "not a JSON object"},
  };
  for (const auto& [edit, message] : cases) {
    SaveWithManifest(ldi, edit);
    EXPECT_THAT(ErrorMessage([&] { LoadLdi(ldi, nullptr); }), HasSubstr(message)) << message;
    LdiMetadata meta;
    EXPECT_THAT(ErrorMessage([&] { LoadLdi(ldi, &meta); }), HasSubstr(message)) << message;
  }
}

TEST(LdiIoTest, LayersMayNotShareFilesAndTheSampleCountMustAgree) {
  TempDir dir;
  const fs::path ldi = dir / "a.ldi";
  SaveWithManifest(ldi, [](nlohmann::json& m) { m["layers"].push_back(m["layers"][0]); });
  EXPECT_THAT(ErrorMessage([&] { LoadLdi(ldi); }), HasSubstr("another layer file already is"));
  SaveWithManifest(ldi, [](nlohmann::json& m) { m["num_samples"] = 7; });
  EXPECT_THAT(ErrorMessage([&] { LoadLdi(ldi); }),
              AllOf(HasSubstr("\"num_samples\" is 7"), HasSubstr("hold 32")));
}

TEST(LdiIoTest, LayerFilesMustBeRegularValidFiles) {
  TempDir dir;
  const fs::path ldi = dir / "a.ldi";
  SaveWithManifest(ldi, [](nlohmann::json&) {});
  fs::remove(ldi / "layer0_links.png");
  ASSERT_EQ(mkfifo((ldi / "layer0_links.png").c_str(), 0600), 0);
  EXPECT_THAT(ErrorMessage([&] { LoadLdi(ldi); }),
              AllOf(HasSubstr("layer0_links.png"), HasSubstr("not a regular file")));
  // Negative depth, and labels outside the DESIGN.md classes.
  SaveWithManifest(ldi, [](nlohmann::json&) {});
  cv::Mat depth(4, 8, CV_32FC1, cv::Scalar(2.0));
  depth.at<float>(1, 3) = -2.0f;
  ASSERT_TRUE(cv::imwrite((ldi / "layer0_depth.exr").string(), depth));
  EXPECT_THAT(ErrorMessage([&] { LoadLdi(ldi); }),
              AllOf(HasSubstr("layer0_depth.exr"), HasSubstr("at pixel 3,1")));
  SaveWithManifest(ldi, [](nlohmann::json&) {});
  cv::Mat labels(4, 8, CV_8UC1, cv::Scalar(200));
  ASSERT_TRUE(cv::imwrite((ldi / "layer0_labels.png").string(), labels));
  EXPECT_THAT(ErrorMessage([&] { LoadLdi(ldi); }),
              AllOf(HasSubstr("layer0_labels.png"), HasSubstr("label 200")));
  // A layer of another size.
  SaveWithManifest(ldi, [](nlohmann::json&) {});
  ASSERT_TRUE(cv::imwrite((ldi / "layer0_matte.png").string(), cv::Mat(8, 16, CV_8UC3)));
  EXPECT_THAT(ErrorMessage([&] { LoadLdi(ldi); }), HasSubstr("the file is 16x8"));
}

}  // namespace
}  // namespace eyelevel
