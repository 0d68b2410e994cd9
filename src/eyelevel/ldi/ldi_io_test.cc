#include "eyelevel/ldi/ldi_io.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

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

}  // namespace
}  // namespace eyelevel
