// `eyelevel eval depth` and `eyelevel eval pairs`: evaluation on data from outside the generator.
//   depth: panoramas with true depth (NAME_rgb.* + NAME_depth*.*): the depth network's estimate
//          against the truth (compare --depth's metrics, raw and median-aligned), and where the
//          camera height is known, the error of the floor-fit scale.
//   pairs: two-height panorama pairs (NAME_top.* + NAME_bottom.*, the bottom camera below the
//          top one): the top image adapted by the shift, scored against the bottom one, for the
//          "do nothing" baseline, an oracle whole-image row shift, the parallax baseline and the
//          LDI (PSNR, SSIM, WS-PSNR as `compare` computes them).
// Both read only what the folder holds, write report.md and report.json and never modify inputs.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "eyelevel/image/image.h"
#include "eyelevel/metrics/depth_compare.h"
#include "eyelevel/pipeline/compare.h"

namespace eyelevel {

// ---------------------------------------------------------------------------------------------
// Depth files of other data sets.

// How the values of a depth file become radial metres. Float files (EXR, float TIFF) are metres
// whatever the convention, except kRelative; the conventions differ for integer files.
enum class DepthConvention {
  kMetres,       // 16-bit: 1 unit = 1 m (`compare --units m`).
  kMillimetres,  // 16-bit: 1 unit = 1 mm, 0 invalid (Structured3D).
  kStanford,     // 16-bit: 1 unit = 1/512 m, 0 and 65535 invalid (Stanford2D3D).
  kMatterport,   // 16-bit: 1 unit = 1/4000 m (0.25 mm), 0 invalid (Matterport3D).
  kRelative,     // Unknown units (any file type): values kept as they are, 0 invalid; only
                 // scale-invariant or median-aligned metrics mean anything.
};

// Metres per unit of Matterport3D's 16-bit depth PNGs.
inline constexpr double kMatterportMetresPerUnit = 1.0 / 4000.0;

// "m", "mm", "stanford", "matterport", "relative" (nullopt for any other name).
std::optional<DepthConvention> ParseDepthConvention(const std::string& name);
// The name ParseDepthConvention reads.
const char* DepthConventionName(DepthConvention convention);

// A depth file read by ReadDepthFile.
struct DepthFile {
  DepthMap depth;         // Radial metres, or the file's own units when `relative`; NaN invalid.
  bool relative = false;  // Read with DepthConvention::kRelative.
  bool integer = false;   // The file holds integer codes (8/16-bit), not floats.
};

// Reads a depth map following `convention`: float files in metres (kRelative: as they are),
// 16-bit files converted by the convention (invalid codes become NaN, see DepthConvention).
// `convention` unset: float files are metres, and an integer file is an Error saying its units are
// unknown and listing `units_hint` (how to give them). An 8-bit file is an Error ("not a depth
// map") unless kRelative. `role` names the file in messages ("reference depth map"). The file is
// decoded twice (once to learn its pixel type). Throws Error for missing or unreadable files.
DepthFile ReadDepthFile(const std::filesystem::path& path,
                        std::optional<DepthConvention> convention, const std::string& role,
                        const std::string& units_hint = "");

// The metrics of one DepthMetrics as JSON: abs_rel, rmse, rmse_log, delta1..3.
nlohmann::json DepthMetricsJson(const DepthMetrics& metrics);

// ---------------------------------------------------------------------------------------------
// eval depth

// One panorama of an `eval depth` folder: NAME_rgb.EXT and NAME_depth[_SUFFIX].EXT.
struct DepthPanoramaFiles {
  std::string name;
  std::filesystem::path rgb;
  std::filesystem::path depth;
  // From the depth file's suffix: _mm, _stanford, _matterport, _relative; none = plain
  // NAME_depth.EXT (metres if float; an integer file then needs --units).
  std::optional<DepthConvention> suffix;
};

// The colour and depth extensions `eval depth` pairs (lower-case, with the dot).
inline const std::vector<std::string> kDepthEvalColorExtensions = {".png", ".jpg", ".jpeg", ".exr",
                                                                   ".hdr"};
inline const std::vector<std::string> kDepthEvalDepthExtensions = {".exr", ".png", ".tif", ".tiff"};

// What a file is in an `eval depth` folder.
struct DepthEvalName {
  enum Kind { kOther, kRgb, kDepth } kind = kOther;
  std::string name;                       // NAME (kRgb, kDepth).
  std::optional<DepthConvention> suffix;  // kDepth: the unit suffix, if any.
};
// What the file name of `path` is (the name only is parsed; errors name the whole path):
// NAME_rgb.{png,jpg,jpeg,exr,hdr} is kRgb; NAME_depth.{exr,png,tif,tiff} and NAME_depth_SUFFIX.*
// are kDepth (NAME is everything before the last "_depth"); hidden files and every other name are
// kOther. Throws Error for a depth name whose suffix is not mm, stanford, matterport or relative,
// or with an empty NAME.
DepthEvalName ParseDepthEvalName(const std::filesystem::path& path);

// The panoramas of `folder`, sorted by name. Hidden files, folders and other names are ignored.
// Throws Error when the folder is missing or holds no panorama, when a NAME has a colour file and
// no depth file or the other way round, or two of either.
std::vector<DepthPanoramaFiles> ListDepthPanoramas(const std::filesystem::path& folder);

struct DepthEvalOptions {
  std::filesystem::path folder;          // Panoramas with true depth (ListDepthPanoramas).
  std::filesystem::path output;          // Report folder (created if missing; not inside `folder`).
  std::filesystem::path weights;         // Depth network weight file; empty = models/depth_net.pt.
  std::optional<DepthConvention> units;  // Overrides every file's suffix when set.
  // True depth at or above this many metres is invalid (Matterport3D marks one pixel 1e10);
  // not applied to relative files.
  double max_depth_m = 1000.0;
  // Camera height above the floor in metres for every metric panorama (relative ones skipped).
  std::optional<double> capture_height_m;
  std::map<std::string, double> capture_heights_m;  // Per NAME; overrides capture_height_m.

  void Check() const;
};

// The floor fit of one panorama whose camera height is known.
struct FloorScaleResult {
  double capture_height_m = 0.0;
  std::optional<double> fitted_scale;  // Scale the floor fit gave the network depth.
  // median(truth) / median(network depth) over the valid pixels: the raw comparison's scale.
  double ideal_scale = 0.0;
  std::optional<double> scale_error;      // |fitted_scale / ideal_scale - 1|.
  std::optional<DepthComparison> scaled;  // The floor-scaled depth against the truth.
  std::string failure;                    // Why the floor fit failed ("" when it did not).
};

struct DepthEvalPanorama {
  DepthPanoramaFiles files;
  DepthConvention convention = DepthConvention::kMetres;  // As read (float files: kMetres).
  bool relative = false;  // Truth in unknown units: raw metrics not meaningful.
  int rgb_width = 0, rgb_height = 0, depth_width = 0, depth_height = 0;
  DepthComparison comparison;             // Network depth (own scale) against the truth.
  std::optional<FloorScaleResult> floor;  // When a camera height applies.
  std::filesystem::path estimate;         // OUT/NAME_est_depth.exr (network scale).
};

struct DepthEvalResult {
  std::vector<DepthEvalPanorama> panoramas;
  double seconds = 0.0;
};

// Estimates the depth of every panorama with the network and scores it against the truth; writes
// OUT/NAME_est_depth.exr, report.md and report.json. Throws Error on bad input (before any
// output is written where it can be checked up front).
DepthEvalResult RunDepthEval(const DepthEvalOptions& options);

// The Markdown report: one table of every panorama (raw and median-aligned rows, plus the
// floor-scaled row where a camera height was given) and the means over panoramas.
std::string FormatDepthEvalMarkdown(const DepthEvalResult& result, const DepthEvalOptions& options);

// ---------------------------------------------------------------------------------------------
// eval pairs

// One two-height pair: NAME_top.EXT and NAME_bottom.EXT (EXT png, jpg, jpeg, exr or hdr).
struct ImagePairFiles {
  std::string name;
  std::filesystem::path top;
  std::filesystem::path bottom;
};

// The pairs of `folder`, sorted by name; other names are ignored. Throws Error when the folder is
// missing or holds no pair, or a NAME lacks one half or has two files of one.
std::vector<ImagePairFiles> ListImagePairs(const std::filesystem::path& folder);

// `image` with its rows moved down by `rows` (up when negative): row y of the result is row
// clamp(y - rows, 0, H - 1) of `image`, so the rows shifted in repeat the edge row.
ImageF ShiftRows(const ImageF& image, int rows);

// The whole-image row shift in [-max_rows, max_rows] whose ShiftRows(image, s) has the best PSNR
// against `reference` (same size); ties go to the smaller |s|, then to the negative one. An oracle:
// it looks at the reference.
int BestRowShift(const ImageF& image, const ImageF& reference, int max_rows);

// The methods of `eval pairs`, in report order.
inline const std::vector<std::string> kPairMethods = {"identity", "row-shift", "parallax", "ldi"};

struct PairsEvalOptions {
  std::filesystem::path folder;   // Two-height pairs (ListImagePairs).
  std::filesystem::path output;   // Report folder (created if missing; not inside `folder`).
  double shift_m = -0.20;         // Eye shift from the top camera to the bottom one, metres.
  std::filesystem::path weights;  // Depth network weight file; empty = models/depth_net.pt.
  int max_row_shift = 40;         // Row-shift search range, rows either way.
  // Camera height of the top images: the floor fit scales the estimated depth (else the
  // network's own scale).
  std::optional<double> capture_height_m;

  void Check() const;
};

struct PairResult {
  ImagePairFiles files;
  std::map<std::string, CompareResult> scores;  // By kPairMethods name.
  int row_shift = 0;                            // Chosen by BestRowShift.
  std::string depth_scale;  // "network", "floor fit", or "floor fit failed: ...; network".
};

struct PairsEvalResult {
  std::vector<PairResult> pairs;
  double seconds = 0.0;
};

// Scores every pair; writes OUT/NAME_parallax.png, OUT/NAME_ldi.png, report.md and report.json.
PairsEvalResult RunPairsEval(const PairsEvalOptions& options);

// The Markdown report: pair x method (PSNR, SSIM, WS-PSNR), the means, and the differences
// ldi - parallax and ldi - row-shift.
std::string FormatPairsEvalMarkdown(const PairsEvalResult& result, const PairsEvalOptions& options);

}  // namespace eyelevel
