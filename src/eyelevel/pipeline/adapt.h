// `eyelevel adapt`: re-render a panorama at another eye height from its depth map.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "eyelevel/depth/floor_fit.h"
#include "eyelevel/depth/pano_pose.h"
#include "eyelevel/export/ldi_mesh.h"
#include "eyelevel/geometry/perspective.h"
#include "eyelevel/image/io.h"
#include "eyelevel/inpaint/inpainter.h"
#include "eyelevel/ldi/builder.h"
#include "eyelevel/render/parallax.h"
#include "eyelevel/render/stereo_render.h"

namespace eyelevel {

class DepthNetwork;

enum class AdaptMethod {
  kLdi,       // Layered depth image with inpainted hidden layers (paper Sec. 4.2; the default).
  kParallax,  // Grid mesh + interpolation of the disoccluded holes (the paper's baseline).
};

// Parses "ldi" or "parallax" (throws Error on other names, listing the valid ones).
AdaptMethod ParseAdaptMethod(const std::string& name);

// How a cubemap output is stored (geometry/cubemap.h: faces r l u d f b, each seen from inside):
// one image in ffmpeg's c3x2 layout (row 0: r l u, row 1: d f b; `v360=e:c3x2` makes the same),
// or six square files "<stem>_<face><ext>".
enum class CubemapLayout { kC3x2, kFaces };

// Parses "c3x2" or "faces" (throws Error on other names, listing the valid ones).
CubemapLayout ParseCubemapLayout(const std::string& name);
const char* CubemapLayoutName(CubemapLayout layout);

// The files a panorama output `path` becomes: `path` itself, or with kFaces its six faces
// "<stem>_r<ext>" ... "<stem>_b<ext>" in the order r l u d f b.
std::vector<std::filesystem::path> PanoramaFiles(const std::filesystem::path& path,
                                                 std::optional<CubemapLayout> cubemap);

struct AdaptOptions {
  std::filesystem::path input;  // Equirect panorama (2:1), any supported format.
  // Adapted panorama (.png, .jpg, .webp, .tif, .exr); PNG and TIFF are 16-bit when the input
  // has more than 8 bits per channel (16-bit PNG/TIFF, EXR, HDR).
  std::filesystem::path output;
  std::filesystem::path depth;  // Radial depth map of the input; empty = estimate it.
  DepthReadOptions depth_read;  // How integer depth files convert to metres.
  double shift_m = 0.0;         // Eye shift dy in metres, positive = up.
  AdaptMethod method = AdaptMethod::kLdi;
  std::filesystem::path labels;  // Optional semantic labels (uint8 PNG) guiding the LDI's edges.
  // Optional occlusion-boundary map of the input (`estimate --boundary-out`), with `depth` only:
  // estimated depth brings its own.
  std::filesystem::path boundary;
  InpainterKind inpainter = InpainterKind::kLearned;  // How the LDI fills hidden regions.
  std::string models_dir;  // Folder of the networks' weights; empty = the shipped models/.
  // Depth network weight file used when depth is estimated; empty = depth_net.pt in models_dir.
  std::filesystem::path depth_weights;
  // Camera height above the floor: scales estimated depth so the fitted floor lies this far
  // below the eye (unused with a depth file, whose scale is taken as metric).
  std::optional<double> capture_height_m;
  std::filesystem::path labels_out;  // Optional: PNG of the labels used (estimated or given).
  // Level a tilted capture so the shift is truly vertical: the pitch and roll come from the
  // file's Photo Sphere XMP (GPano:PosePitchDegrees / PoseRollDegrees) when present, else from
  // the floor fit of estimated depth (when above kFloorTiltDeg); the panorama is rotated to the
  // level frame, shifted, and rotated back.
  bool level = true;
  std::filesystem::path estimated_depth_out;  // Optional: EXR of the estimated input depth.
  LdiBuildOptions ldi;            // LDI construction (max_shift_m grows to cover the shift).
  std::filesystem::path ldi_out;  // Optional: also save the built LDI folder here.
  // Optional: also export the LDI as a glTF binary (+ manifest) for the web / VR viewer; needs
  // capture_height_m (the scene's floor is placed at y = 0).
  std::filesystem::path export_glb;
  LdiMeshOptions export_mesh;     // Mesh options of that export (capture height filled in).
  double max_depth_slope = 20.0;  // Parallax discontinuity threshold, see ParallaxOptions.
  int width = 0;                  // Output panorama size; 0 x 0 = the input size.
  int height = 0;
  std::filesystem::path hole_mask_out;  // Optional: PNG, 255 where the shift disoccluded.
  std::filesystem::path depth_out;      // Optional: EXR, radial depth seen from the new eye.
  std::vector<PerspectiveCamera> perspectives;  // Headset-like views of the adapted panorama.
  int jpeg_quality = 95;                        // JPEG outputs only.
  // Omnidirectional stereo instead of a mono panorama (LDI only; render/stereo_render.h): both
  // eyes, each width x height, packed in this layout into the output, the hole mask and the
  // depth. Stereo stays in the levelled frame (its eyes must lie on a horizontal circle).
  std::optional<StereoLayout> stereo;
  double ipd_m = kDefaultIpdM;  // Eye separation of the stereo output.
  // A cubemap instead of an equirect panorama (output, hole mask and depth alike), with faces
  // of face_size pixels (0 = a quarter of the panorama's width, its resolution at the equator).
  // Perspective views still sample the equirect render.
  std::optional<CubemapLayout> cubemap;
  int face_size = 0;
  // Optional: a PNG contact sheet of what the run saw and made (InspectionSheet's tiles), with
  // each tile inspect_tile_width wide (and half that high).
  std::filesystem::path inspect_out;
  int inspect_tile_width = 512;

  // Throws Error when an option is out of range or inconsistent.
  void Check() const;
};

// What RunAdapt wrote and measured.
struct AdaptReport {
  std::vector<std::filesystem::path> written;  // Every output file, panorama first.
  double hole_fraction = 0.0;                  // Share of output pixels that were holes.
  double seconds = 0.0;                        // Wall time of the whole run.
};

// Networks loaded by one RunAdapt and kept for the next (a batch loads them once). A network is
// reloaded when a run asks for other weights or another inpainter.
struct AdaptModels {
  std::shared_ptr<const DepthNetwork> depth_network;
  std::filesystem::path depth_weights;  // What depth_network was loaded for (as requested).
  std::string depth_models_dir;
  std::unique_ptr<Inpainter> inpainter;
  InpainterKind inpainter_kind = InpainterKind::kLearned;
  std::string inpainter_models_dir;
};

// Where a run is, for progress displays: the stage just begun and the share of the run done.
using AdaptStageCallback = std::function<void(std::string_view stage, double fraction)>;

// Reads the inputs, checks them (one clear Error per problem), renders and writes the outputs
// atomically. Warnings (depth resampled, shift beyond the nearest surface) go to the log.
// `models` (may be null) supplies and keeps the networks; `on_stage` (may be empty) hears of
// each stage.
AdaptReport RunAdapt(const AdaptOptions& options, AdaptModels* models = nullptr,
                     const AdaptStageCallback& on_stage = {});

// Largest eye shift |dy| any method accepts, metres: the LDI builder's limit (builder.h).
inline constexpr double kMaxEyeShiftM = 5.0;
// Fewest rows of a panorama adapt accepts (a 2:1 panorama of 8 x 4 pixels or more).
inline constexpr int kMinPanoramaRows = 4;
// Largest capture or eye height accepted, metres.
inline constexpr double kMaxHeightM = 100.0;

// Throws Error unless `shift_m` is finite and within +-kMaxEyeShiftM.
void CheckEyeShift(double shift_m);

// Throws Error naming `option` unless `height_m` is finite, positive and at most kMaxHeightM.
void CheckHeight(double height_m, const std::string& option);

// The shift dy from either an explicit shift or capture and eye heights (dy = E - H); a capture
// height may accompany an explicit shift (it then only scales estimated depth). Throws Error
// unless exactly one of the two forms is given, when a height fails CheckHeight or the shift
// CheckEyeShift.
double ResolveShift(std::optional<double> shift_m, std::optional<double> capture_height_m,
                    std::optional<double> eye_height_m);

// Path of perspective view `camera` next to `output`: "<stem>_<tag><ext>".
std::filesystem::path PerspectiveOutputPath(const std::filesystem::path& output,
                                            const PerspectiveCamera& camera);

// Loaded and validated inputs of one adapt run (exposed for tests and benchmarks).
struct AdaptInputs {
  ColorImage color;
  DepthMap depth;   // Resampled to the colour size when needed.
  LabelMap labels;  // Empty unless a labels file was given (resampled by nearest neighbour).
  ImageF boundary;  // Occlusion-boundary probabilities of the depth network v2 (else empty).
};

// Reads optional semantic labels for a panorama of size w x h (empty path = none); a 2:1 map of
// another size is resampled by nearest neighbour.
LabelMap LoadAdaptLabels(const std::filesystem::path& labels, int width, int height);

// Reads an occlusion-boundary probability map (`estimate --boundary-out`: grey PNG, 255 = 1; or
// a one-value-per-pixel float EXR in [0, 1]) for a panorama of width x height (empty path =
// none); a 2:1 map of another size is resampled bilinearly. Throws Error for a colour image,
// values outside [0, 1] or another aspect.
ImageF LoadBoundaryMap(const std::filesystem::path& path, int width, int height);

// A rendered view and the files it goes to: the panorama at `output` (resized to width x
// height when non-zero), optional hole mask and depth, and perspective views next to it.
struct AdaptedView {
  ImageF color;
  DepthMap depth;
  ImageU8 hole_mask;
};
struct ViewOutputs {
  std::filesystem::path output;
  int width = 0;
  int height = 0;
  std::filesystem::path hole_mask_out;
  std::filesystem::path depth_out;
  std::vector<PerspectiveCamera> perspectives;
  int jpeg_quality = 95;  // JPEG and WebP.
  // Photo Sphere XMP and the source's EXIF / ICC for a JPEG or PNG panorama output (its size is
  // filled in); nullopt = none.
  std::optional<PanoOutputMetadata> metadata;
  // Omnidirectional stereo (ldi render): both eyes packed in this layout, width x height each.
  std::optional<StereoLayout> stereo;
  double ipd_m = kDefaultIpdM;
  // PNG and TIFF panoramas (and views) at 16 bits per channel: the input had more than 8.
  bool sixteen_bit = false;
  // A cubemap instead of the equirect (see AdaptOptions::cubemap); width x height must be 0.
  std::optional<CubemapLayout> cubemap;
  int face_size = 0;
};
// Both eyes of a stereo render, each resized to width x height when non-zero (0 x 0 = the LDI
// size), packed in `layout`: colour, depth and hole mask alike.
AdaptedView PackStereoView(const StereoRenderResult& stereo, StereoLayout layout, int width,
                           int height);

// Throws Error unless `ipd_m` is a usable eye separation (1 to 500 mm) and the outputs suit a
// stereo panorama in `layout` (no perspective views; a VR photo is a JPEG, `output`'s extension).
void CheckStereoOutputs(StereoLayout layout, double ipd_m,
                        const std::vector<PerspectiveCamera>& perspectives,
                        const std::string& output_extension);

// Throws Error unless a cubemap output can be made as asked: a face size in 0..16384 (0 = the
// default), no --size (which sizes an equirect), and mono (a stereo pair is two equirects).
void CheckCubemapOutputs(const std::optional<CubemapLayout>& cubemap, int face_size, int width,
                         const std::optional<StereoLayout>& stereo);

// Writes `view` (colour in `encoding`) to the outputs, atomically; appends the paths written.
// A packed stereo view (outputs.stereo) is written as it is: PackStereoView did the resizing.
void WriteAdaptedView(const AdaptedView& view, ColorEncoding encoding, const ViewOutputs& outputs,
                      std::vector<std::filesystem::path>* written);

// The pictures of one adapt run, in the frame the shift was made in (levelled when the capture
// was levelled), for people to look at. Tiles, row-major in 2 columns:
//   1 the input            2 its depth (ColorizeDepth: near pale yellow to far blue, sky black)
//   3 the labels           4 the occlusion-boundary probability (network v2; grey = none)
//   5 the depth edges: the input dimmed, foreground edge pixels red, the background pixels across
//     their cuts cyan (LDI only)
//   6 the hidden layer: the input dimmed, the first inpainted layer's samples in their colours
//     (LDI only)
//   7 the adapted panorama 8 it with the disoccluded pixels magenta
// `color` is sRGB; `ldi` and `discontinuities` may be null (parallax: tiles 5 and 6 stay grey).
struct InspectionInputs {
  const ImageF* color = nullptr;  // The input, sRGB, 3 channels.
  const DepthMap* depth = nullptr;
  const LabelMap* labels = nullptr;  // May be empty.
  const ImageF* boundary = nullptr;  // May be empty.
  const Discontinuities* discontinuities = nullptr;
  const Ldi* ldi = nullptr;  // Its colours in the encoding of `ldi_encoding`.
  ColorEncoding ldi_encoding = ColorEncoding::kSrgb;
  const ImageF* adapted = nullptr;     // sRGB.
  const ImageU8* hole_mask = nullptr;  // 1 (or 255) where the shift disoccluded.
};
ImageF InspectionSheet(const InspectionInputs& inputs, int tile_width);

// The GPano pose of `path`, or nullopt when it has none or exiv2 cannot read the file (an EXR,
// a damaged header): the pose is optional information, never a reason to fail.
std::optional<PanoPose> ReadPanoPoseIfAny(const std::filesystem::path& path);

// Tilts below these are left alone: any XMP pose, and floor fits of network depth (whose normals
// are a degree or two off on level captures).
inline constexpr double kXmpTiltDeg = 0.1;
inline constexpr double kFloorTiltDeg = 2.0;

// The rotation that levels `input` (LevelFromCamera, depth/level.h): from its Photo Sphere XMP
// pose when it has one, else from `floor` when its tilt exceeds kFloorTiltDeg; nullopt for a
// level (or unknown) capture. Files exiv2 cannot read count as having no pose.
std::optional<Eigen::Matrix3d> FindLeveling(const std::filesystem::path& input,
                                            const std::optional<FloorFit>& floor);

// Reads and validates the panorama and its depth map (2:1, matching aspect, some valid depth).
AdaptInputs LoadAdaptInputs(const std::filesystem::path& input, const std::filesystem::path& depth,
                            const DepthReadOptions& depth_read);

// Vertical clearance in metres between the capture eye and the nearest surface in the direction
// of the shift (up for dy > 0, down for dy < 0), measured over the pixels within 30 degrees of
// that pole; nullopt when no surface is seen there (open sky).
std::optional<double> VerticalClearance(const DepthMap& depth, double shift_m);

}  // namespace eyelevel
