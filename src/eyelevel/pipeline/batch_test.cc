#include "eyelevel/pipeline/batch.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "eyelevel/image/io.h"
#include "eyelevel/synth/analytic_room.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;

void Touch(const fs::path& path) { std::ofstream(path) << "x"; }

TEST(BatchInputsTest, FoldersGiveTheirPanoramasSortedFilesAreTakenAsGiven) {
  const TempDir temp("eyelevel_batch_inputs_");
  const fs::path& dir = temp.path();
  fs::create_directories(dir / "photos" / "sub");
  for (const char* name : {"photos/b.JPG", "photos/a.png", "photos/.hidden.png", "photos/notes.txt",
                           "photos/sub/c.exr", "single.weird"}) {
    Touch(dir / name);
  }
  const auto flat = ExpandBatchInputs({dir / "single.weird", dir / "photos"}, false);
  ASSERT_EQ(flat.size(), 3u);
  EXPECT_EQ(flat[0], dir / "single.weird");  // A file is taken as given; it fails as an item.
  EXPECT_EQ(flat[1], dir / "photos" / "a.png");
  EXPECT_EQ(flat[2], dir / "photos" / "b.JPG");
  const auto deep = ExpandBatchInputs({dir / "photos"}, true);
  ASSERT_EQ(deep.size(), 3u);
  EXPECT_EQ(deep[2], dir / "photos" / "sub" / "c.exr");
  EXPECT_THROW(ExpandBatchInputs({dir / "missing"}, false), Error);
  fs::create_directories(dir / "empty");
  EXPECT_THROW(ExpandBatchInputs({dir / "empty"}, true), Error);
}

TEST(BatchNameTest, TemplatesFillEveryPlaceholderAndRefuseBadOnes) {
  BatchNameFields fields;
  fields.shift_m = 0.25;
  EXPECT_EQ(DefaultBatchNameTemplate(fields), "{stem}_shift{shift_mm}mm.{ext}");
  EXPECT_EQ(BatchOutputName("in/pano.jpg", DefaultBatchNameTemplate(fields), fields),
            "pano_shift+250mm.jpg");
  fields.eye_height_m = 1.65;
  EXPECT_EQ(BatchOutputName("in/pano.JPEG", DefaultBatchNameTemplate(fields), fields),
            "pano_eye1650mm.JPEG");
  EXPECT_EQ(BatchOutputName("in/pano.webp", "{stem}.{ext}", fields), "pano.webp");
  EXPECT_EQ(BatchOutputName("in/pano.bmp", "{stem}.{ext}", fields), "pano.png");
  EXPECT_EQ(BatchOutputName("in/sky.hdr", "{stem}.{ext}", fields), "sky.exr");
  EXPECT_EQ(BatchOutputName("in/pano.tif", "{stem}_{shift_mm}.jpg", fields), "pano_+250.jpg");
  fields.shift_m = -0.1;
  EXPECT_EQ(BatchOutputName("p.png", "{shift_mm}.{ext}", fields), "-100.png");
  for (const char* bad : {"{stem", "stem}", "{size}.png", "{stem}/x.png", "", ".."}) {
    EXPECT_THROW(BatchOutputName("p.png", bad, fields), Error) << bad;
  }
  fields.eye_height_m.reset();
  EXPECT_THROW(BatchOutputName("p.png", "{eye_mm}.png", fields), Error);
}

// Five small panoramas of the analytic room, the third one not 2:1.
struct FivePanoramas {
  explicit FivePanoramas(const fs::path& dir) : in(dir / "in"), out(dir / "out") {
    fs::create_directories(in);
    fs::create_directories(out);
    ImageF rgb;
    AnalyticRoom().Render(Eigen::Vector3d(0.0, 1.4, 0.0), 128, 64, &rgb, nullptr, nullptr);
    for (int i = 0; i < 5; ++i) {
      const fs::path path = in / ("pano" + std::to_string(i) + ".png");
      WriteColor(path, {i == 2 ? ImageF(100, 64, 3, 0.5f) : rgb, ColorEncoding::kSrgb});
    }
    adapt.capture_height_m = 1.4;
    adapt.shift_m = 0.2;
    adapt.method = AdaptMethod::kParallax;  // The batch logic, not the renderer, is tested.
    batch.inputs = {in};
    batch.output_dir = out;
  }
  size_t OutputCount() const {
    size_t n = 0;
    for (const auto& entry : fs::directory_iterator(out)) n += entry.is_regular_file();
    return n;
  }
  fs::path in, out;
  AdaptOptions adapt;
  BatchOptions batch;
};

TEST(AdaptBatchTest, OneBadFileAmongFiveGivesFourOutputsAndASummary) {
  const TempDir temp("eyelevel_batch_run_");
  FivePanoramas f(temp.path());
  const BatchReport report = RunAdaptBatch(f.adapt, f.batch);
  EXPECT_EQ(report.done, 4);
  EXPECT_EQ(report.failed, 1);
  EXPECT_EQ(report.skipped, 0);
  ASSERT_EQ(report.items.size(), 5u);
  EXPECT_EQ(report.items[2].status, BatchItem::Status::kFailed);
  EXPECT_NE(report.items[2].error.find("not 2:1"), std::string::npos) << report.items[2].error;
  EXPECT_EQ(f.OutputCount(), 4u);  // And no temporary file.
  EXPECT_TRUE(fs::exists(f.out / "pano0_eye1600mm.png"));
  EXPECT_FALSE(fs::exists(f.out / "pano2_eye1600mm.png"));
  const nlohmann::json j = BatchReportJson(report);
  EXPECT_EQ(j["done"], 4);
  EXPECT_EQ(j["failed"], 1);
  EXPECT_EQ(j["items"][2]["status"], "failed");
  EXPECT_EQ(j["items"][0]["status"], "done");
  EXPECT_TRUE(j["items"][0].contains("hole_fraction"));

  // A re-run skips what is done and still reports the bad file.
  const BatchReport again = RunAdaptBatch(f.adapt, f.batch);
  EXPECT_EQ(again.skipped, 4);
  EXPECT_EQ(again.failed, 1);
  EXPECT_EQ(again.done, 0);
  // Another shift under the same name is redone, not skipped; and --force redoes a done one.
  AdaptOptions other = f.adapt;
  other.shift_m = 0.1;
  f.batch.inputs = {f.in / "pano0.png"};
  f.batch.name_template = "{stem}_eye1600mm.png";
  EXPECT_EQ(RunAdaptBatch(other, f.batch).done, 1);
  EXPECT_EQ(RunAdaptBatch(other, f.batch).skipped, 1);
  f.batch.force = true;
  EXPECT_EQ(RunAdaptBatch(other, f.batch).done, 1);
  EXPECT_EQ(f.OutputCount(), 4u);
}

TEST(AdaptBatchTest, TheNetworksAreLoadedOnceForManyRuns) {
  const TempDir temp("eyelevel_batch_models_");
  FivePanoramas f(temp.path());
  AdaptModels models;
  AdaptOptions options = f.adapt;
  options.method = AdaptMethod::kLdi;
  options.inpainter = InpainterKind::kDiffusion;
  options.input = f.in / "pano0.png";
  options.output = f.out / "a.png";
  RunAdapt(options, &models);
  ASSERT_TRUE(models.depth_network && models.inpainter);
  const auto* network = models.depth_network.get();
  const Inpainter* inpainter = models.inpainter.get();
  options.input = f.in / "pano1.png";
  options.output = f.out / "b.png";
  RunAdapt(options, &models);
  EXPECT_EQ(models.depth_network.get(), network);
  EXPECT_EQ(models.inpainter.get(), inpainter);
  options.inpainter = InpainterKind::kExemplar;  // Another inpainter is loaded when asked for.
  options.output = f.out / "c.png";
  RunAdapt(options, &models);
  EXPECT_EQ(models.inpainter->name(), "exemplar");
}

TEST(AdaptBatchTest, PerFileOutputsAndClashingNamesAreRefused) {
  const TempDir temp("eyelevel_batch_refuse_");
  FivePanoramas f(temp.path());
  AdaptOptions with_mask = f.adapt;
  with_mask.hole_mask_out = f.out / "holes.png";
  EXPECT_THROW(RunAdaptBatch(with_mask, f.batch), Error);
  BatchOptions no_dir = f.batch;
  no_dir.output_dir = temp.path() / "missing";
  EXPECT_THROW(RunAdaptBatch(f.adapt, no_dir), Error);
  // Every input named the same: the first is written, the others fail with the reason.
  BatchOptions clash = f.batch;
  clash.name_template = "same.png";
  const BatchReport report = RunAdaptBatch(f.adapt, clash);
  EXPECT_EQ(report.done, 1);
  EXPECT_EQ(report.failed, 4);
  EXPECT_NE(report.items[1].error.find("also the output of"), std::string::npos);
  EXPECT_EQ(f.OutputCount(), 1u);
}

}  // namespace
}  // namespace eyelevel
