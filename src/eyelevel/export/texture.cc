#include "eyelevel/export/texture.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

// One pyramid level of FillEmptyTexels: colour sums and the weight (number of known level-0
// texels) behind them; after the push, `sum` holds the mean colour of every texel.
struct Level {
  int width = 0, height = 0, channels = 0;
  std::vector<float> sum;     // width x height x channels.
  std::vector<float> weight;  // width x height.
  size_t Index(int x, int y) const { return static_cast<size_t>(y) * width + x; }
};

// The next coarser level: each texel sums the 2 x 2 block below it (columns wrap, a last odd row
// stands alone).
Level Pull(const Level& fine) {
  Level coarse;
  coarse.width = (fine.width + 1) / 2;
  coarse.height = (fine.height + 1) / 2;
  coarse.channels = fine.channels;
  coarse.sum.assign(static_cast<size_t>(coarse.width) * coarse.height * coarse.channels, 0.0f);
  coarse.weight.assign(static_cast<size_t>(coarse.width) * coarse.height, 0.0f);
  for (int y = 0; y < fine.height; ++y) {
    for (int x = 0; x < fine.width; ++x) {
      const size_t f = fine.Index(x, y), c = coarse.Index(x / 2, y / 2);
      if (fine.weight[f] <= 0.0f) continue;
      coarse.weight[c] += fine.weight[f];
      for (int ch = 0; ch < fine.channels; ++ch) {
        coarse.sum[c * coarse.channels + ch] += fine.sum[f * fine.channels + ch];
      }
    }
  }
  return coarse;
}

// Turns the sums of the known texels of `level` into means.
void Normalize(Level& level) {
  for (size_t i = 0; i < level.weight.size(); ++i) {
    if (level.weight[i] <= 0.0f) continue;
    for (int ch = 0; ch < level.channels; ++ch)
      level.sum[i * level.channels + ch] /= level.weight[i];
  }
}

// Fills the unknown texels of `fine` (normalised) from `coarse` (normalised and complete):
// bilinear between the coarse texel centres, wrapping in x and clamped in y.
void Push(const Level& coarse, Level& fine) {
  for (int y = 0; y < fine.height; ++y) {
    const double cy = std::clamp((y + 0.5) / 2.0 - 0.5, 0.0, coarse.height - 1.0);
    const int y0 = static_cast<int>(cy), y1 = std::min(y0 + 1, coarse.height - 1);
    const double fy = cy - y0;
    for (int x = 0; x < fine.width; ++x) {
      const size_t f = fine.Index(x, y);
      if (fine.weight[f] > 0.0f) continue;
      const double cx = (x + 0.5) / 2.0 - 0.5;
      const int xf = static_cast<int>(std::floor(cx));
      const double fx = cx - xf;
      const int x0 = (xf % coarse.width + coarse.width) % coarse.width;
      const int x1 = (x0 + 1) % coarse.width;
      for (int ch = 0; ch < fine.channels; ++ch) {
        auto at = [&](int xx, int yy) {
          return static_cast<double>(coarse.sum[coarse.Index(xx, yy) * coarse.channels + ch]);
        };
        const double top = (1.0 - fx) * at(x0, y0) + fx * at(x1, y0);
        const double bottom = (1.0 - fx) * at(x0, y1) + fx * at(x1, y1);
        fine.sum[f * fine.channels + ch] = static_cast<float>((1.0 - fy) * top + fy * bottom);
      }
      fine.weight[f] = 1.0f;
    }
  }
}

}  // namespace

TextureFormat ParseTextureFormat(const std::string& text) {
  if (text == "png") return TextureFormat::kPng;
  if (text == "jpeg" || text == "jpg") return TextureFormat::kJpeg;
  throw Error("--texture-format must be png or jpeg (got '" + text + "')");
}

std::string TextureFormatName(TextureFormat format) {
  return format == TextureFormat::kPng ? "png" : "jpeg";
}

std::string TextureMimeType(TextureFormat format) {
  return format == TextureFormat::kPng ? "image/png" : "image/jpeg";
}

void TextureOptions::Check() const {
  if (!(max_size >= kMinTextureCap && max_size <= kMaxTextureCap)) {
    throw Error("--max-texture must be in [" + std::to_string(kMinTextureCap) + ", " +
                std::to_string(kMaxTextureCap) + "] texels (got " + std::to_string(max_size) + ")");
  }
  if (!(jpeg_quality >= 1 && jpeg_quality <= 100)) {
    throw Error("--texture-quality must be in [1, 100] (got " + std::to_string(jpeg_quality) + ")");
  }
}

void FillEmptyTexels(ImageU8& texture, const ImageU8& known) {
  EL_CHECK(known.width() == texture.width() && known.height() == texture.height() &&
           known.channels() == 1);
  const int w = texture.width(), h = texture.height(), channels = texture.channels();
  bool any_known = false, any_unknown = false;
  for (uint8_t k : known.values()) (k ? any_known : any_unknown) = true;
  if (!any_known || !any_unknown) return;

  Level base;
  base.width = w;
  base.height = h;
  base.channels = channels;
  base.sum.assign(static_cast<size_t>(w) * h * channels, 0.0f);
  base.weight.assign(static_cast<size_t>(w) * h, 0.0f);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!known.at(x, y)) continue;
      const size_t i = base.Index(x, y);
      base.weight[i] = 1.0f;
      for (int ch = 0; ch < channels; ++ch) base.sum[i * channels + ch] = texture.at(x, y, ch);
    }
  }
  // Pull until a level has no hole (at the latest at 1 x 1, which holds every known texel).
  std::vector<Level> pyramid;
  pyramid.push_back(std::move(base));
  while (std::find(pyramid.back().weight.begin(), pyramid.back().weight.end(), 0.0f) !=
         pyramid.back().weight.end()) {
    pyramid.push_back(Pull(pyramid.back()));
  }
  for (Level& level : pyramid) Normalize(level);
  for (size_t k = pyramid.size() - 1; k > 0; --k) Push(pyramid[k], pyramid[k - 1]);
  const Level& filled = pyramid[0];
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (known.at(x, y)) continue;
      const size_t i = filled.Index(x, y);
      for (int ch = 0; ch < channels; ++ch) {
        texture.at(x, y, ch) = static_cast<uint8_t>(
            std::lround(std::clamp(filled.sum[i * channels + ch], 0.0f, 255.0f)));
      }
    }
  }
}

std::pair<int, int> CappedTextureSize(int width, int height, int max_size) {
  EL_CHECK(width > 0 && height > 0 && max_size > 0);
  const int longest = std::max(width, height);
  if (longest <= max_size) return {width, height};
  const double scale = static_cast<double>(max_size) / longest;
  auto side = [&](int n) {
    return std::clamp(static_cast<int>(std::lround(n * scale)), 1, max_size);
  };
  return {side(width), side(height)};
}

ImageU8 CapTextureSize(const ImageU8& texture, int max_size) {
  const auto [w, h] = CappedTextureSize(texture.width(), texture.height(), max_size);
  if (w == texture.width() && h == texture.height()) return texture;
  const int type = CV_8UC(texture.channels());
  const cv::Mat source(texture.height(), texture.width(), type,
                       const_cast<uint8_t*>(texture.data()));
  ImageU8 capped(w, h, texture.channels());
  cv::Mat target(h, w, type, capped.data());
  cv::resize(source, target, cv::Size(w, h), 0.0, 0.0, cv::INTER_AREA);
  EL_CHECK(target.data == capped.data());  // Written in place.
  return capped;
}

EncodedTexture EncodeTexture(const ImageU8& rgb, const TextureOptions& options) {
  EL_CHECK(rgb.channels() == 3 && !rgb.empty());
  const cv::Mat image(rgb.height(), rgb.width(), CV_8UC3, const_cast<uint8_t*>(rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
  EncodedTexture encoded;
  encoded.mime_type = TextureMimeType(options.format);
  const bool png = options.format == TextureFormat::kPng;
  const std::vector<int> params =
      png ? std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, 6}
          : std::vector<int>{cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality,
                             cv::IMWRITE_JPEG_OPTIMIZE, 1};
  if (!cv::imencode(png ? ".png" : ".jpg", bgr, encoded.bytes, params)) {
    throw Error(TextureFormatName(options.format) + " encoding of a layer texture failed");
  }
  return encoded;
}

}  // namespace eyelevel
