#include "eyelevel/pipeline/adapt.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "eyelevel/depth/estimator.h"
#include "eyelevel/depth/level.h"
#include "eyelevel/depth/pano_pose.h"
#include "eyelevel/depth/vr_photo.h"
#include "eyelevel/export/gltf_export.h"
#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/decode.h"
#include "eyelevel/image/resample.h"
#include "eyelevel/image/visualize.h"
#include "eyelevel/ldi/ldi_io.h"
#include "eyelevel/render/ldi_render.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/timer.h"

namespace eyelevel {
namespace fs = std::filesystem;

namespace {

std::string SizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

void CheckColorExtension(const fs::path& path, const std::string& what) {
  const std::string ext = LowerExtension(path);
  if (ext != ".png" && ext != ".jpg" && ext != ".jpeg" && ext != ".exr" && ext != ".webp" &&
      ext != ".tif" && ext != ".tiff") {
    throw Error(path.string() + ": " + what +
                " must end in .png, .jpg, .jpeg, .webp, .tif, .tiff or .exr");
  }
}

// Throws Error unless the panorama `path` of w x h is 2:1 and at least kMinPanoramaRows high
// (the smallest the renderers handle).
void CheckPanoramaShape(const fs::path& path, int w, int h) {
  if (w != 2 * h) {
    throw Error(path.string() + ": panorama is " + SizeText(w, h) +
                ", not 2:1 (an equirectangular 360 image is twice as wide as it is high)");
  }
  if (h < kMinPanoramaRows) {
    throw Error(path.string() + ": panorama is too small (" + SizeText(w, h) + "; at least " +
                SizeText(2 * kMinPanoramaRows, kMinPanoramaRows) + ")");
  }
}

// Whether the map `what` read from `path` (map_w x map_h) must be resized to the panorama's
// width x height: a 2:1 map of another size is, with a warning; another aspect throws Error.
bool NeedsResize(const fs::path& path, const std::string& what, int map_w, int map_h, int width,
                 int height) {
  if (map_w == width && map_h == height) return false;
  if (map_w != 2 * map_h) {
    throw Error(path.string() + ": " + what + " is " + SizeText(map_w, map_h) +
                " but the panorama is " + SizeText(width, height));
  }
  spdlog::warn("{}: {} is {}, resized to the panorama's {}", path.string(), what,
               SizeText(map_w, map_h), SizeText(width, height));
  return true;
}

}  // namespace

AdaptMethod ParseAdaptMethod(const std::string& name) {
  if (name == "ldi") return AdaptMethod::kLdi;
  if (name == "parallax") return AdaptMethod::kParallax;
  throw Error("unknown method '" + name + "' (available: ldi, parallax)");
}

CubemapLayout ParseCubemapLayout(const std::string& name) {
  if (name == "c3x2") return CubemapLayout::kC3x2;
  if (name == "faces") return CubemapLayout::kFaces;
  throw Error("unknown cubemap layout '" + name + "' (available: c3x2, faces)");
}

const char* CubemapLayoutName(CubemapLayout layout) {
  return layout == CubemapLayout::kC3x2 ? "c3x2" : "faces";
}

std::vector<fs::path> PanoramaFiles(const fs::path& path, std::optional<CubemapLayout> cubemap) {
  if (!cubemap || *cubemap == CubemapLayout::kC3x2) return {path};
  std::vector<fs::path> files;
  for (const CubeFace face : kCubeFaces) {
    files.push_back(path.parent_path() /
                    (path.stem().string() + "_" + CubeFaceName(face) + path.extension().string()));
  }
  return files;
}

void CheckCubemapOutputs(const std::optional<CubemapLayout>& cubemap, int face_size, int width,
                         const std::optional<StereoLayout>& stereo) {
  if (!cubemap) {
    if (face_size != 0) throw Error("--face-size needs --cubemap");
    return;
  }
  if (face_size < 0 || face_size > 16384) throw Error("--face-size must be in 1..16384 pixels");
  if (width != 0) {
    throw Error("--size sets an equirect panorama's size; with --cubemap, use --face-size");
  }
  if (stereo)
    throw Error("--cubemap and --stereo cannot be combined (a stereo pair is two equirects)");
}

void AdaptOptions::Check() const {
  if (input.empty()) throw Error("no input panorama given");
  if (output.empty()) throw Error("no output path given (-o)");
  if (capture_height_m) CheckHeight(*capture_height_m, "--capture-height-m");
  if (!estimated_depth_out.empty() && !depth.empty()) {
    throw Error("--estimated-depth-out needs depth estimation (no --depth)");
  }
  if (!estimated_depth_out.empty() && LowerExtension(estimated_depth_out) != ".exr") {
    throw Error(estimated_depth_out.string() + ": estimated depth must be an .exr file");
  }
  if (!labels_out.empty() && !depth.empty() && labels.empty()) {
    throw Error(
        "--labels-out: no labels to write (give --labels, or leave out --depth so the "
        "network estimates them)");
  }
  if (!labels_out.empty() && LowerExtension(labels_out) != ".png") {
    throw Error(labels_out.string() + ": labels output must be a .png file");
  }
  CheckEyeShift(shift_m);
  if ((width == 0) != (height == 0) || width < 0 || height < 0) {
    throw Error("--size must be WxH with both sides positive");
  }
  if (width != 0 && width != 2 * height) {
    throw Error("--size " + SizeText(width, height) + " is not 2:1 (equirect panoramas are 2:1)");
  }
  if (!(max_depth_slope > 0.0)) throw Error("--max-depth-slope must be positive");
  if (jpeg_quality < 1 || jpeg_quality > 100) throw Error("--jpeg-quality must be in 1..100");
  CheckColorExtension(output, "output");
  if (!hole_mask_out.empty() && LowerExtension(hole_mask_out) != ".png") {
    throw Error(hole_mask_out.string() + ": hole mask must be a .png file");
  }
  if (!depth_out.empty() && LowerExtension(depth_out) != ".exr") {
    throw Error(depth_out.string() + ": depth output must be an .exr file");
  }
  if (!inspect_out.empty() && LowerExtension(inspect_out) != ".png") {
    throw Error(inspect_out.string() + ": the inspection sheet must be a .png file");
  }
  if (inspect_tile_width < 16 || inspect_tile_width > 4096 || inspect_tile_width % 2 != 0) {
    throw Error("--inspect-tile-width must be an even number of pixels in 16..4096");
  }
  for (const PerspectiveCamera& camera : perspectives) camera.Check();
  if (method == AdaptMethod::kParallax &&
      (!ldi_out.empty() || !labels.empty() || !boundary.empty() || !export_glb.empty())) {
    throw Error("--labels, --boundary, --ldi-out and --export-glb need --method ldi");
  }
  if (!boundary.empty() && depth.empty()) {
    throw Error("--boundary needs --depth (estimated depth comes with its own boundary map)");
  }
  if (stereo) {
    if (method != AdaptMethod::kLdi) throw Error("--stereo needs --method ldi");
    CheckStereoOutputs(*stereo, ipd_m, perspectives, LowerExtension(output));
  }
  CheckCubemapOutputs(cubemap, face_size, width, stereo);
  if (!export_glb.empty()) {
    if (!capture_height_m) {
      throw Error("--export-glb needs --capture-height-m (it places the scene's floor at y = 0)");
    }
    GltfExportOptions g;
    g.output = export_glb;
    g.capture_height_m = capture_height_m;
    g.mesh = export_mesh;
    g.Check();
  }
  ldi.Check();
}

void CheckEyeShift(double shift_m) {
  if (!(std::abs(shift_m) <= kMaxEyeShiftM)) {
    throw Error(
        fmt::format("the eye shift must be a finite number of metres within +-{:g}, got {:g}",
                    kMaxEyeShiftM, shift_m));
  }
}

void CheckHeight(double height_m, const std::string& option) {
  if (!(height_m > 0.0 && height_m <= kMaxHeightM)) {
    throw Error(fmt::format("{} must be a positive height in metres, at most {:g}, got {:g}",
                            option, kMaxHeightM, height_m));
  }
}

double ResolveShift(std::optional<double> shift_m, std::optional<double> capture_height_m,
                    std::optional<double> eye_height_m) {
  // --capture-height-m may come with --shift-m: it then only scales estimated depth.
  if (shift_m && eye_height_m) {
    throw Error("give either --shift-m or --capture-height-m with --eye-height-m, not both");
  }
  if (capture_height_m) CheckHeight(*capture_height_m, "--capture-height-m");
  if (eye_height_m) CheckHeight(*eye_height_m, "--eye-height-m");
  if (shift_m) {
    CheckEyeShift(*shift_m);
    return *shift_m;
  }
  if (!capture_height_m || !eye_height_m) {
    throw Error(
        "the eye shift is missing: pass --shift-m DY, or both --capture-height-m H and "
        "--eye-height-m E");
  }
  CheckEyeShift(*eye_height_m - *capture_height_m);
  return *eye_height_m - *capture_height_m;
}

fs::path PerspectiveOutputPath(const fs::path& output, const PerspectiveCamera& camera) {
  return output.parent_path() /
         (output.stem().string() + "_" + camera.Tag() + output.extension().string());
}

std::optional<PanoPose> ReadPanoPoseIfAny(const fs::path& path) {
  try {
    return ReadPanoPose(path);
  } catch (const Error& e) {
    spdlog::debug("{}: no Photo Sphere pose read ({})", path.string(), e.what());
    return std::nullopt;
  }
}

std::optional<Eigen::Matrix3d> FindLeveling(const fs::path& input,
                                            const std::optional<FloorFit>& floor) {
  const std::optional<PanoPose> pose = ReadPanoPoseIfAny(input);
  double pitch = 0.0, roll = 0.0;
  std::string source;
  Eigen::Matrix3d rotation;
  if (pose && pose->HasTilt()) {
    pitch = pose->pitch_deg.value_or(0.0);
    roll = pose->roll_deg.value_or(0.0);
    if (std::max(std::abs(pitch), std::abs(roll)) < kXmpTiltDeg) return std::nullopt;
    source = "the file's Photo Sphere pose";
    rotation = pose->LevelingRotation();
  } else if (floor) {
    pitch = floor->pitch_deg;
    roll = floor->roll_deg;
    if (std::max(std::abs(pitch), std::abs(roll)) < kFloorTiltDeg) return std::nullopt;
    source = "the floor fit";
    rotation = floor->LevelingRotation();
  } else {
    return std::nullopt;
  }
  spdlog::info(
      "levelling the capture (pitch {:+.1f}, roll {:+.1f} deg, from {}) so the shift is "
      "vertical",
      pitch, roll, source);
  return rotation;
}

AdaptInputs LoadAdaptInputs(const fs::path& input, const fs::path& depth_path,
                            const DepthReadOptions& depth_read) {
  AdaptInputs inputs;
  inputs.color = ReadColor(input);
  const int w = inputs.color.rgb.width(), h = inputs.color.rgb.height();
  CheckPanoramaShape(input, w, h);
  inputs.depth = ReadDepth(depth_path, depth_read);
  const int dw = inputs.depth.width(), dh = inputs.depth.height();
  if (dw != w || dh != h) {
    if (dw != 2 * dh) {
      throw Error(depth_path.string() + ": depth map is " + SizeText(dw, dh) +
                  " but the panorama is " + SizeText(w, h) + " (the aspect ratios differ)");
    }
    spdlog::info("{}: depth map is {}, resampled to the panorama's {}", depth_path.string(),
                 SizeText(dw, dh), SizeText(w, h));
    inputs.depth = ResizeDepth(inputs.depth, w, h);
  }
  size_t finite = 0;
  for (float d : inputs.depth.values()) finite += std::isfinite(d) ? 1 : 0;
  if (finite == 0) {
    throw Error(depth_path.string() + ": depth map has no valid pixel (all zero, NaN or infinite)");
  }
  return inputs;
}

std::optional<double> VerticalClearance(const DepthMap& depth, double shift_m) {
  if (shift_m == 0.0) return std::nullopt;
  const int w = depth.width(), h = depth.height();
  const double min_abs_lat = DegToRad(60.0);
  double clearance = std::numeric_limits<double>::infinity();
  for (int y = 0; y < h; ++y) {
    const double lat = EquirectPixelToLonLat(0, y, w, h).lat;
    if ((shift_m > 0) != (lat > 0) || std::abs(lat) < min_abs_lat) continue;
    const double s = std::abs(std::sin(lat));
    for (int x = 0; x < w; ++x) {
      const float d = depth.at(x, y);
      if (std::isfinite(d)) clearance = std::min(clearance, d * s);
    }
  }
  if (!std::isfinite(clearance)) return std::nullopt;
  return clearance;
}

LabelMap LoadAdaptLabels(const fs::path& labels, int width, int height) {
  if (labels.empty()) return {};
  CheckInputFile(labels, "label map");
  LabelMap map = ReadLabels(labels);
  if (NeedsResize(labels, "label map", map.width(), map.height(), width, height)) {
    map = ResizeNearest(map, width, height);
  }
  return map;
}

ImageF LoadBoundaryMap(const fs::path& path, int width, int height) {
  if (path.empty()) return {};
  CheckInputFile(path, "boundary map");
  const ImageF rgb = ReadColor(path).rgb;  // Grey files come as three equal channels.
  ImageF map(rgb.width(), rgb.height(), 1);
  for (int y = 0; y < rgb.height(); ++y) {
    for (int x = 0; x < rgb.width(); ++x) {
      const float* p = rgb.pixel(x, y);
      if (p[0] != p[1] || p[1] != p[2]) {
        throw Error(path.string() + ": a boundary map must be grey (pixel " + std::to_string(x) +
                    "," + std::to_string(y) + " has different colour channels)");
      }
      if (!(p[0] >= 0.0f && p[0] <= 1.0f)) {
        throw Error(path.string() + ": a boundary map holds probabilities in [0, 1], got " +
                    std::to_string(p[0]));
      }
      map.at(x, y) = p[0];
    }
  }
  if (NeedsResize(path, "boundary map", map.width(), map.height(), width, height)) {
    map = ResizeEquirect(map, width, height);
  }
  return map;
}

AdaptedView PackStereoView(const StereoRenderResult& stereo, StereoLayout layout, int width,
                           int height) {
  ScopedTimer timer("pack stereo");
  const int w = width > 0 ? width : stereo.color[0].width();
  const int h = height > 0 ? height : stereo.color[0].height();
  if (w == stereo.color[0].width() && h == stereo.color[0].height()) {  // No copy per eye.
    return {PackStereo(stereo.color[0], stereo.color[1], layout),
            PackStereo(stereo.depth[0], stereo.depth[1], layout),
            PackStereo(stereo.hole_mask[0], stereo.hole_mask[1], layout)};
  }
  AdaptedView eyes[2];
  for (int e = 0; e < 2; ++e) {
    eyes[e].color = ResizeEquirect(stereo.color[e], w, h);
    eyes[e].depth = ResizeDepth(stereo.depth[e], w, h);
    eyes[e].hole_mask = ResizeNearest(stereo.hole_mask[e], w, h);
  }
  return {PackStereo(eyes[0].color, eyes[1].color, layout),
          PackStereo(eyes[0].depth, eyes[1].depth, layout),
          PackStereo(eyes[0].hole_mask, eyes[1].hole_mask, layout)};
}

void CheckStereoOutputs(StereoLayout layout, double ipd_m,
                        const std::vector<PerspectiveCamera>& perspectives,
                        const std::string& output_extension) {
  if (!(ipd_m >= 0.001 && ipd_m <= 0.5)) throw Error("--ipd-mm must be in 1..500");
  if (layout == StereoLayout::kVrPhoto && output_extension != ".jpg" &&
      output_extension != ".jpeg") {
    throw Error("--stereo vr-photo writes a JPEG (.jpg): the format embeds the right eye's JPEG");
  }
  if (!perspectives.empty()) {
    throw Error(
        "--perspective renders one eye's view; it cannot be combined with --stereo (render the "
        "mono panorama for headset views)");
  }
}

namespace {

// Writes one panorama-like image (an equirect, a c3x2 cubemap or a face) to `path` with
// outputs.metadata (its size filled in) when the format takes it, atomically.
void WritePanoramaFile(const fs::path& path, const ImageF& color, ColorEncoding encoding,
                       const ViewOutputs& outputs, const PanoOutputMetadata* meta) {
  if (meta && LowerExtension(path) != ".exr") {
    // The metadata goes into the temporary file, so the output still appears whole or not at all.
    PanoOutputMetadata sized = *meta;
    sized.width = color.width();
    sized.height = color.height();
    WriteAtomically(path, [&](const fs::path& temp) {
      WriteColor(temp, {color, encoding}, outputs.sixteen_bit, outputs.jpeg_quality);
      WritePanoMetadata(temp, sized);
    });
  } else {
    WriteColor(path, {color, encoding}, outputs.sixteen_bit, outputs.jpeg_quality);
  }
}

// WriteAdaptedView's cubemap outputs: the panorama, hole mask and depth each as one c3x2 image
// or six faces, resampled from the equirect view.
void WriteCubemapView(const AdaptedView& view, ColorEncoding encoding, const ViewOutputs& outputs,
                      std::vector<fs::path>* written) {
  ScopedTimer timer("write cubemap");
  const CubemapLayout layout = *outputs.cubemap;
  const int n = outputs.face_size > 0 ? outputs.face_size : std::max(1, view.color.height() / 2);
  std::vector<std::optional<CubeFace>> faces = {std::nullopt};
  if (layout == CubemapLayout::kFaces) faces.assign(kCubeFaces.begin(), kCubeFaces.end());
  const std::vector<fs::path> files = PanoramaFiles(outputs.output, layout);
  std::vector<fs::path> masks, depths;
  if (!outputs.hole_mask_out.empty()) masks = PanoramaFiles(outputs.hole_mask_out, layout);
  if (!outputs.depth_out.empty()) depths = PanoramaFiles(outputs.depth_out, layout);
  std::optional<PanoOutputMetadata> meta = outputs.metadata;
  if (meta) meta->cubemap_layout = CubemapLayoutName(layout);
  for (size_t i = 0; i < faces.size(); ++i) {
    if (meta && faces[i]) meta->cube_face = std::string(1, CubeFaceName(*faces[i]));
    WritePanoramaFile(files[i], EquirectToCubemap(view.color, n, faces[i]), encoding, outputs,
                      meta ? &*meta : nullptr);
    written->push_back(files[i]);
  }
  for (size_t i = 0; i < masks.size(); ++i) {
    WriteMask(masks[i], EquirectLabelsToCubemap(view.hole_mask, n, faces[i]));
    written->push_back(masks[i]);
  }
  for (size_t i = 0; i < depths.size(); ++i) {
    WriteDepth(depths[i], EquirectDepthToCubemap(view.depth, n, faces[i]));
    written->push_back(depths[i]);
  }
}

// WriteAdaptedView's VR photo: `view` holds both eyes packed top-bottom (PackStereoView); the
// JPEG gets the left eye with the right one embedded, the hole mask and depth stay packed.
void WriteVrPhotoView(const AdaptedView& view, ColorEncoding encoding, const ViewOutputs& outputs,
                      std::vector<fs::path>* written) {
  ScopedTimer timer("write VR photo");
  const int w = view.color.width(), h = view.color.height() / 2;
  const ImageF srgb = ConvertEncoding(ColorImage{view.color, encoding}, ColorEncoding::kSrgb).rgb;
  ImageF eyes[2] = {ImageF(w, h, 3), ImageF(w, h, 3)};
  for (int e = 0; e < 2; ++e) {
    std::copy_n(srgb.pixel(0, e * h), static_cast<size_t>(w) * h * 3, eyes[e].data());
  }
  PanoOutputMetadata meta = outputs.metadata.value_or(PanoOutputMetadata{});
  meta.ipd_m = outputs.ipd_m;
  WriteVrPhotoJpeg(outputs.output, eyes[0], eyes[1], outputs.jpeg_quality, meta);
  written->push_back(outputs.output);
  if (!outputs.hole_mask_out.empty()) {
    WriteMask(outputs.hole_mask_out, view.hole_mask);
    written->push_back(outputs.hole_mask_out);
  }
  if (!outputs.depth_out.empty()) {
    WriteDepth(outputs.depth_out, view.depth);
    written->push_back(outputs.depth_out);
  }
}

}  // namespace

void WriteAdaptedView(const AdaptedView& view, ColorEncoding encoding, const ViewOutputs& outputs,
                      std::vector<fs::path>* written) {
  if (outputs.cubemap) {
    EL_CHECK_EQ(outputs.width, 0);
    WriteCubemapView(view, encoding, outputs, written);
  } else if (outputs.stereo == StereoLayout::kVrPhoto) {
    WriteVrPhotoView(view, encoding, outputs, written);
  } else {
    ScopedTimer timer("write outputs");
    const int w = outputs.width > 0 ? outputs.width : view.color.width();
    const int h = outputs.height > 0 ? outputs.height : view.color.height();
    const bool resize = w != view.color.width() || h != view.color.height();
    WritePanoramaFile(outputs.output, resize ? ResizeEquirect(view.color, w, h) : view.color,
                      encoding, outputs, outputs.metadata ? &*outputs.metadata : nullptr);
    written->push_back(outputs.output);
    if (!outputs.hole_mask_out.empty()) {
      WriteMask(outputs.hole_mask_out,
                resize ? ResizeNearest(view.hole_mask, w, h) : view.hole_mask);
      written->push_back(outputs.hole_mask_out);
    }
    if (!outputs.depth_out.empty()) {
      WriteDepth(outputs.depth_out, resize ? ResizeDepth(view.depth, w, h) : view.depth);
      written->push_back(outputs.depth_out);
    }
  }
  for (const PerspectiveCamera& camera : outputs.perspectives) {
    const fs::path path = PerspectiveOutputPath(outputs.output, camera);
    // Perspective views sample the full-resolution render.
    WriteColor(path, {EquirectToPerspective(view.color, camera), encoding}, outputs.sixteen_bit,
               outputs.jpeg_quality);
    written->push_back(path);
  }
}

ImageF InspectionSheet(const InspectionInputs& in, int tile_width) {
  EL_CHECK(in.color != nullptr && in.depth != nullptr && in.adapted != nullptr);
  const ImageF& color = *in.color;
  const int w = color.width(), h = color.height();
  constexpr Rgb kEdgeColor{1.0f, 0.1f, 0.1f};
  constexpr Rgb kCutColor{0.1f, 0.9f, 1.0f};
  constexpr Rgb kHoleColor{1.0f, 0.0f, 1.0f};
  constexpr float kDim = 0.35f;
  std::vector<ImageF> tiles(8);
  tiles[0] = color;
  tiles[1] = ColorizeDepth(*in.depth);
  if (in.labels && !in.labels->empty()) tiles[2] = ColorizeLabels(*in.labels);
  if (in.boundary && !in.boundary->empty()) tiles[3] = GreyImage(*in.boundary);
  if (in.discontinuities) {
    // Cut pixels first, so that a pixel that is both shows as an edge.
    ImageU8 cuts(w, h, 1, 0), edges(w, h, 1, 0);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        edges.at(x, y) = in.discontinuities->edge_id.at(x, y) >= 0;
        cuts.at(x, y) = !edges.at(x, y) && in.discontinuities->cuts.at(x, y) != 0;
      }
    }
    // Thick enough to stay visible once the tile is shrunk.
    const int radius = std::max(0, w / tile_width / 2);
    tiles[4] = PaintMask(PaintMask(color, DilateMask(cuts, radius), kCutColor, kDim),
                         DilateMask(edges, radius), kEdgeColor);
  }
  if (in.ldi) {
    ImageF hidden = color;
    for (float& v : hidden.values()) v *= kDim;
    for (size_t i = 0; i < in.ldi->num_samples(); ++i) {
      const LdiSample& s = in.ldi->sample(i);
      if (s.layer != 1) continue;
      float* p = hidden.pixel(s.x, s.y);
      for (int c = 0; c < 3; ++c) {
        const float v = std::clamp(s.rgb[c], 0.0f, 1.0f);
        p[c] = in.ldi_encoding == ColorEncoding::kLinear ? LinearToSrgb(v) : v;
      }
    }
    tiles[5] = std::move(hidden);
  }
  tiles[6] = *in.adapted;
  if (in.hole_mask) tiles[7] = PaintMask(*in.adapted, *in.hole_mask, kHoleColor);
  return ContactSheet(tiles, 2, tile_width, tile_width / 2);
}

namespace {

// The view's colour as sRGB for display, clamped to [0, 1].
ImageF DisplaySrgb(const ImageF& rgb, ColorEncoding encoding) {
  ColorImage converted = ConvertEncoding(ColorImage{rgb, encoding}, ColorEncoding::kSrgb);
  for (float& v : converted.rgb.values()) v = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
  return std::move(converted.rgb);
}

// Writes the InspectionSheet of one run to options.inspect_out and appends it to `written`.
void WriteInspectionSheet(const AdaptOptions& options, const AdaptInputs& inputs,
                          const Discontinuities* discontinuities, const Ldi* ldi,
                          const AdaptedView& view, std::vector<fs::path>* written) {
  const ImageF color = DisplaySrgb(inputs.color.rgb, inputs.color.encoding);
  // The adapted view may have another size (--size): show it at the input's.
  ImageF adapted = DisplaySrgb(view.color, inputs.color.encoding);
  ImageU8 holes = view.hole_mask;
  if (adapted.width() != color.width()) {
    adapted = ResizeEquirect(adapted, color.width(), color.height());
    holes = ResizeNearest(holes, color.width(), color.height());
  }
  InspectionInputs in;
  in.color = &color;
  in.depth = &inputs.depth;
  in.labels = &inputs.labels;
  in.boundary = &inputs.boundary;
  in.discontinuities = discontinuities;
  in.ldi = ldi;
  in.ldi_encoding = inputs.color.encoding;
  in.adapted = &adapted;
  in.hole_mask = &holes;
  WriteColor(options.inspect_out,
             ColorImage{InspectionSheet(in, options.inspect_tile_width), ColorEncoding::kSrgb});
  written->push_back(options.inspect_out);
}

}  // namespace

AdaptReport RunAdapt(const AdaptOptions& options, AdaptModels* models,
                     const AdaptStageCallback& on_stage) {
  ScopedTimer total("adapt");
  options.Check();
  AdaptModels local_models;
  if (!models) models = &local_models;
  auto stage = [&](std::string_view name, double fraction) {
    if (on_stage) on_stage(name, fraction);
  };
  CheckInputFile(options.input, "input panorama");
  if (!options.depth.empty()) CheckInputFile(options.depth, "depth map");
  if (!options.labels.empty()) CheckInputFile(options.labels, "label map");
  if (!options.boundary.empty()) CheckInputFile(options.boundary, "boundary map");
  std::vector<fs::path> outputs = PanoramaFiles(options.output, options.cubemap);
  if (!options.labels_out.empty()) outputs.push_back(options.labels_out);
  if (!options.estimated_depth_out.empty()) outputs.push_back(options.estimated_depth_out);
  for (const fs::path* extra : {&options.hole_mask_out, &options.depth_out}) {
    if (extra->empty()) continue;
    for (const fs::path& file : PanoramaFiles(*extra, options.cubemap)) outputs.push_back(file);
  }
  if (!options.inspect_out.empty()) outputs.push_back(options.inspect_out);
  if (!options.export_glb.empty()) {
    outputs.push_back(options.export_glb);
    outputs.push_back(SceneManifestPath(options.export_glb));
  }
  for (const PerspectiveCamera& camera : options.perspectives) {
    outputs.push_back(PerspectiveOutputPath(options.output, camera));
  }
  for (size_t i = 0; i < outputs.size(); ++i) {
    CheckOutputPath(outputs[i], {options.input, options.depth, options.labels, options.boundary});
    for (size_t j = 0; j < i; ++j) {
      if (outputs[i] == outputs[j]) throw Error(outputs[i].string() + ": given as two outputs");
    }
  }
  if (!options.ldi_out.empty()) {
    CheckOutputPath(options.ldi_out,
                    {options.input, options.depth, options.labels, options.boundary},
                    OutputKind::kFolder);
    CheckLdiOutput(options.ldi_out);
  }

  AdaptReport report;
  std::optional<FloorFit> estimated_floor;
  stage(options.depth.empty() ? "estimate depth" : "read inputs", 0.0);
  AdaptInputs inputs = [&] {
    ScopedTimer timer("read inputs");
    if (!options.depth.empty()) {
      return LoadAdaptInputs(options.input, options.depth, options.depth_read);
    }
    AdaptInputs estimated;
    estimated.color = ReadColor(options.input);
    CheckPanoramaShape(options.input, estimated.color.rgb.width(), estimated.color.rgb.height());
    if (!models->depth_network || models->depth_weights != options.depth_weights ||
        models->depth_models_dir != options.models_dir) {
      models->depth_network = LoadDepthNetwork(options.depth_weights, options.models_dir);
      models->depth_weights = options.depth_weights;
      models->depth_models_dir = options.models_dir;
    }
    const std::shared_ptr<const DepthNetwork> network = models->depth_network;
    DepthEstimateOptions estimate;
    estimate.capture_height_m = options.capture_height_m;
    DepthEstimate e = EstimateDepth(NetworkInput(estimated.color), *network, estimate);
    if (options.capture_height_m) {
      spdlog::info(
          "depth: estimated by the network, scaled x{:.3f} so the fitted floor is {:.2f} "
          "m below the camera",
          e.scale, *options.capture_height_m);
    } else {
      spdlog::info(
          "depth: estimated by the network, in its own metric scale (pass "
          "--capture-height-m to scale it by the floor)");
    }
    estimated_floor = e.floor;
    estimated.depth = std::move(e.depth);
    estimated.labels = std::move(e.labels);
    estimated.boundary = std::move(e.boundary);
    if (!options.estimated_depth_out.empty()) {
      WriteDepth(options.estimated_depth_out, estimated.depth);
      report.written.push_back(options.estimated_depth_out);
    }
    return estimated;
  }();
  if (const auto clearance = VerticalClearance(inputs.depth, options.shift_m);
      clearance && std::abs(options.shift_m) >= *clearance) {
    spdlog::warn(
        "the shift of {:+.3f} m takes the eye past the nearest surface {} it ({:.3f} m away): "
        "the adapted view will be broken",
        options.shift_m, options.shift_m > 0 ? "above" : "below", *clearance);
  }

  if (options.method == AdaptMethod::kLdi && !options.labels.empty()) {
    inputs.labels =
        LoadAdaptLabels(options.labels, inputs.color.rgb.width(), inputs.color.rgb.height());
  }
  if (!options.boundary.empty()) {
    inputs.boundary =
        LoadBoundaryMap(options.boundary, inputs.color.rgb.width(), inputs.color.rgb.height());
  }
  if (!options.labels_out.empty() && !inputs.labels.empty()) {
    WriteLabels(options.labels_out, inputs.labels);
    report.written.push_back(options.labels_out);
  }
  const std::optional<Eigen::Matrix3d> leveling =
      options.level ? FindLeveling(options.input, estimated_floor) : std::nullopt;
  if (leveling) {
    ScopedTimer timer("level");
    inputs.color.rgb = RotateEquirect(inputs.color.rgb, *leveling);
    inputs.depth = RotateEquirectDepth(inputs.depth, *leveling);
    if (!inputs.labels.empty()) inputs.labels = RotateEquirectLabels(inputs.labels, *leveling);
    if (!inputs.boundary.empty()) inputs.boundary = RotateEquirect(inputs.boundary, *leveling);
  }

  AdaptedView view;
  std::optional<AdaptedView> stereo_view;  // Packed, in the levelled frame.
  if (options.method == AdaptMethod::kParallax) {
    stage("render", 0.5);
    ParallaxOptions parallax;
    parallax.shift_m = options.shift_m;
    parallax.max_depth_slope = options.max_depth_slope;
    parallax.output_width = options.width;
    parallax.output_height = options.height;
    ScopedTimer timer("render (parallax)");
    ParallaxResult result = RenderParallax(inputs.color.rgb, inputs.depth, parallax);
    view = {std::move(result.color), std::move(result.depth), std::move(result.hole_mask)};
  } else {
    stage("build LDI", 0.3);
    if (!models->inpainter || models->inpainter_kind != options.inpainter ||
        models->inpainter_models_dir != options.models_dir) {
      InpainterOptions inpainter_options;
      inpainter_options.models_dir = options.models_dir;
      models->inpainter = MakeInpainter(options.inpainter, inpainter_options);
      models->inpainter_kind = options.inpainter;
      models->inpainter_models_dir = options.models_dir;
    }
    const Inpainter* inpainter = models->inpainter.get();
    LdiBuildOptions build = options.ldi;
    build.max_shift_m = std::max(build.max_shift_m, std::abs(options.shift_m));
    LdiBuildStats stats;
    const Ldi ldi = [&] {
      ScopedTimer timer("build LDI (" + std::string(inpainter->name()) + ")");
      return BuildLdi(inputs.color, inputs.depth, inputs.labels.empty() ? nullptr : &inputs.labels,
                      nullptr, *inpainter, build, &stats,
                      inputs.boundary.empty() ? nullptr : &inputs.boundary);
    }();
    spdlog::info("LDI: {} depth edges, {} inpainted regions, {} hidden samples in {} layers",
                 stats.edges, stats.regions, stats.inpainted_samples, ldi.num_layers());
    LdiMetadata meta;  // Provenance of the saved LDI and of the exported scene.
    meta.source = options.input.string();
    meta.inpainter = std::string(inpainter->name());
    meta.max_shift_m = build.max_shift_m;
    meta.capture_height_m = options.capture_height_m;
    if (!options.ldi_out.empty()) {
      SaveLdi(options.ldi_out, ldi, meta);
      report.written.push_back(options.ldi_out);
    }
    if (!options.export_glb.empty()) {
      ScopedTimer export_timer("export glTF");
      GltfExportOptions g;
      g.output = options.export_glb;
      g.capture_height_m = options.capture_height_m;
      g.mesh = options.export_mesh;
      const GltfExportReport exported = ExportLdiGltf(ldi, meta, g);
      spdlog::info("exported {} ({} triangles) and {}", exported.glb.string(), exported.triangles,
                   exported.manifest.string());
      report.written.push_back(exported.glb);
      report.written.push_back(exported.manifest);
    }
    stage("render", 0.85);
    if (options.stereo) {
      ScopedTimer timer("render (ldi, stereo)");
      StereoRenderOptions render;
      render.shift_m = options.shift_m;
      render.ipd_m = options.ipd_m;
      StereoRenderResult result = RenderLdiStereo(ldi, render);
      stereo_view = PackStereoView(result, *options.stereo, options.width, options.height);
      view = {std::move(result.mono.color), std::move(result.mono.depth),
              std::move(result.mono.hole_mask)};
    } else {
      LdiRenderOptions render;
      render.shift_m = options.shift_m;
      ScopedTimer timer("render (ldi)");
      LdiRenderResult result = RenderLdi(ldi, render);
      view = {std::move(result.color), std::move(result.depth), std::move(result.hole_mask)};
    }
    if (!options.inspect_out.empty()) {
      ScopedTimer timer("inspection sheet");
      const Discontinuities disc = FindDiscontinuities(
          inputs.depth, inputs.labels.empty() ? nullptr : &inputs.labels, nullptr,
          build.discontinuities, inputs.boundary.empty() ? nullptr : &inputs.boundary);
      WriteInspectionSheet(options, inputs, &disc, &ldi, view, &report.written);
    }
  }
  if (options.method == AdaptMethod::kParallax && !options.inspect_out.empty()) {
    ScopedTimer timer("inspection sheet");
    WriteInspectionSheet(options, inputs, nullptr, nullptr, view, &report.written);
  }

  if (leveling && !stereo_view) {
    // Back to the capture's own frame.
    ScopedTimer timer("unlevel");
    const Eigen::Matrix3d back = leveling->transpose();
    view.color = RotateEquirect(view.color, back);
    view.depth = RotateEquirectDepth(view.depth, back);
    view.hole_mask = RotateEquirectLabels(view.hole_mask, back);
  }

  size_t holes = 0;
  for (uint8_t m : view.hole_mask.values()) holes += m;
  report.hole_fraction =
      static_cast<double>(holes) / std::max<size_t>(1, view.hole_mask.num_pixels());

  ViewOutputs outputs_spec{options.output,
                           options.width,
                           options.height,
                           options.hole_mask_out,
                           options.depth_out,
                           options.perspectives,
                           options.jpeg_quality,
                           std::nullopt,
                           std::nullopt,
                           kDefaultIpdM,
                           false,
                           options.cubemap,
                           options.face_size};
  {
    // More than 8 bits per channel in (16-bit PNG/TIFF, EXR, HDR): 16 out where the format has it.
    const std::string ext = LowerExtension(options.output);
    outputs_spec.sixteen_bit = (ext == ".png" || ext == ".tif" || ext == ".tiff") &&
                               ReadImageHeader(options.input, "input panorama").bits > 8;
  }
  PanoOutputMetadata meta;
  meta.pose = ReadPanoPoseIfAny(options.input);
  if (stereo_view) {
    if (leveling && meta.pose) meta.pose->pitch_deg = meta.pose->roll_deg = 0.0;
    meta.stereo_layout = StereoLayoutName(*options.stereo);
    meta.ipd_m = options.ipd_m;
    outputs_spec.width = outputs_spec.height = 0;  // PackStereoView resized each eye.
    outputs_spec.stereo = options.stereo;
    outputs_spec.ipd_m = options.ipd_m;
  }
  meta.capture_height_m = options.capture_height_m;
  if (options.capture_height_m) meta.eye_height_m = *options.capture_height_m + options.shift_m;
  meta.shift_m = options.shift_m;
  meta.method = options.method == AdaptMethod::kParallax
                    ? "parallax"
                    : "ldi (" + std::string(InpainterKindName(options.inpainter)) + ")";
  meta.source = options.input;
  outputs_spec.metadata = meta;
  stage("write", 0.95);
  std::vector<fs::path> written;
  WriteAdaptedView(stereo_view ? *stereo_view : view, inputs.color.encoding, outputs_spec,
                   &written);
  report.written.insert(report.written.begin(), written.begin(), written.end());
  report.seconds = total.Seconds();
  return report;
}

}  // namespace eyelevel
