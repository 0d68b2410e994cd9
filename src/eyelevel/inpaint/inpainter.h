// The inpainter interface of the LDI builder (paper Sec. 4.2, "Context-aware inpainting"): one
// problem is a small undistorted local view (a perspective crop centred on a depth edge) with a
// known background-side context and a hole to synthesize behind the foreground. Depth is filled
// first, then colour, as in Shih et al. 2020.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "eyelevel/image/depth_edges.h"  // ContextDepthEdges, the networks' edge input.
#include "eyelevel/image/image.h"

namespace eyelevel {

// One inpainting problem in a local perspective view. All images have the same width and height.
// Pixels that are neither context nor hole are unknown (foreground, or another layer) and must
// not influence the result.
struct InpaintRegion {
  ImageF color;     // 3 channels, sRGB-encoded values in [0, 1]; valid at context pixels.
  DepthMap depth;   // Radial depth in metres (> 0); valid at context pixels.
  ImageU8 context;  // 1 = known background-side pixel, else 0.
  ImageU8 hole;     // 1 = pixel to synthesize, else 0. Never overlaps the context.
  ImageU8 edges;    // 1 = depth-edge pixel inside the context (guidance for the networks).

  int width() const { return context.width(); }
  int height() const { return context.height(); }
  // Throws Error (message naming the field) when the images disagree in size or channels.
  void Check() const;
};

// Fills the hole pixels of inpainting regions. Implementations may run batches in parallel
// internally; the calls themselves are not thread-safe.
class Inpainter {
 public:
  virtual ~Inpainter() = default;
  // Short name used on the command line and in logs ("learned", "exemplar", "diffusion").
  virtual std::string_view name() const = 0;
  // Writes depth (metres, > 0, finite) at every hole pixel of every region from its context.
  // Context pixels are left unchanged.
  virtual void InpaintDepth(std::span<InpaintRegion> regions) const = 0;
  // Writes colour at every hole pixel of every region; called after InpaintDepth, so the hole's
  // depth is known. Context pixels are left unchanged.
  virtual void InpaintColor(std::span<InpaintRegion> regions) const = 0;
};

enum class InpainterKind { kLearned, kExemplar, kDiffusion };

// Parses "learned", "exemplar" or "diffusion"; throws Error naming the valid choices.
InpainterKind ParseInpainterKind(const std::string& text);
std::string_view InpainterKindName(InpainterKind kind);

struct InpainterOptions {
  // Folder with the learned inpainter's weights (inpaint_depth.pt, inpaint_color.pt); empty =
  // the project's models/ folder found next to the binary or in the source tree.
  std::string models_dir;
  int seed = 1;  // Seed of the randomized (exemplar) search.

  // Throws Error on out-of-range values.
  void Check() const;
};

// Creates an inpainter; throws Error when its resources (e.g. weights) cannot be loaded.
// Defined in the eyelevel_inpaint_learned target (factory.cc), which links LibTorch.
std::unique_ptr<Inpainter> MakeInpainter(InpainterKind kind, const InpainterOptions& options);

}  // namespace eyelevel
