// MakeInpainter lives apart from the interface so that modules needing only the interface (ldi/)
// do not link LibTorch through the learned inpainter.
#include "eyelevel/inpaint/diffusion.h"
#include "eyelevel/inpaint/exemplar.h"
#include "eyelevel/inpaint/inpainter.h"
#include "eyelevel/inpaint/learned.h"

namespace eyelevel {

std::unique_ptr<Inpainter> MakeInpainter(InpainterKind kind, const InpainterOptions& options) {
  options.Check();
  switch (kind) {
    case InpainterKind::kLearned:
      return MakeLearnedInpainter(options);
    case InpainterKind::kExemplar:
      return MakeExemplarInpainter(options);
    case InpainterKind::kDiffusion:
      return MakeDiffusionInpainter(options);
  }
  EL_UNREACHABLE();
}

}  // namespace eyelevel
