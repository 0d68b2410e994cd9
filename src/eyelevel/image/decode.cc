#include "eyelevel/image/decode.h"

// libjpeg's headers need size_t and FILE declared first.
#include <jerror.h>
#include <jpeglib.h>
#include <png.h>
#include <spdlog/spdlog.h>
#include <tiffio.h>
#include <webp/decode.h>

#include <algorithm>
#include <csetjmp>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <sstream>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "eyelevel/util/error.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/limits.h"

namespace eyelevel {
namespace fs = std::filesystem;
namespace {

constexpr size_t kHeaderBytes = size_t{1} << 20;  // What the header readers look at, at most.

// Reads up to `max_bytes` of the file (all of it by default).
std::vector<uint8_t> ReadBytes(const fs::path& path, const std::string& what,
                               size_t max_bytes = SIZE_MAX) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open " + what);
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size < 0) throw Error(path.string() + ": cannot read " + what);
  const size_t n = std::min(static_cast<size_t>(size), max_bytes);
  std::vector<uint8_t> bytes(n);
  if (n > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(n))) {
    throw Error(path.string() + ": cannot read " + what + " (read error)");
  }
  return bytes;
}

bool StartsWith(const std::vector<uint8_t>& bytes, const char* magic, size_t n) {
  return bytes.size() >= n && std::memcmp(bytes.data(), magic, n) == 0;
}

std::optional<ImageFormat> Sniff(const std::vector<uint8_t>& b) {
  if (StartsWith(b, "\x89PNG\r\n\x1a\n", 8)) return ImageFormat::kPng;
  if (StartsWith(b, "\xff\xd8\xff", 3)) return ImageFormat::kJpeg;
  if (b.size() >= 12 && StartsWith(b, "RIFF", 4) && std::memcmp(b.data() + 8, "WEBP", 4) == 0) {
    return ImageFormat::kWebp;
  }
  if (StartsWith(b, "II*\0", 4) || StartsWith(b, "MM\0*", 4) || StartsWith(b, "II+\0", 4) ||
      StartsWith(b, "MM\0+", 4)) {
    return ImageFormat::kTiff;
  }
  if (StartsWith(b, "\x76\x2f\x31\x01", 4)) return ImageFormat::kExr;
  if (StartsWith(b, "#?", 2)) return ImageFormat::kHdr;
  return std::nullopt;
}

uint32_t BigEndian32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | p[3];
}

int32_t LittleEndian32(const uint8_t* p) {
  const uint32_t u =
      uint32_t{p[0]} | (uint32_t{p[1]} << 8) | (uint32_t{p[2]} << 16) | (uint32_t{p[3]} << 24);
  int32_t s;
  std::memcpy(&s, &u, sizeof(s));
  return s;
}

// The sizes in a header, as text for messages; `why` says what is wrong with it.
[[noreturn]] void BadHeader(const fs::path& path, const std::string& what, ImageFormat format,
                            const std::string& why) {
  throw Error(path.string() + ": cannot read " + what + " (corrupt " + ImageFormatName(format) +
              " header: " + why + ")");
}

// ---- PNG (libpng, errors and warnings caught) ----

struct PngState {
  const uint8_t* data = nullptr;
  size_t size = 0;
  size_t pos = 0;
  char error[200] = {};
  char warning[200] = {};
};

void PngOnError(png_structp png, png_const_charp message) {
  auto* state = static_cast<PngState*>(png_get_error_ptr(png));
  std::snprintf(state->error, sizeof(state->error), "%s", message);
  png_longjmp(png, 1);
}

void PngOnWarning(png_structp png, png_const_charp message) {
  auto* state = static_cast<PngState*>(png_get_error_ptr(png));
  std::snprintf(state->warning, sizeof(state->warning), "%s", message);
}

void PngOnRead(png_structp png, png_bytep out, size_t n) {
  auto* state = static_cast<PngState*>(png_get_io_ptr(png));
  if (state->size - state->pos < n) png_error(png, "the file is cut short");
  std::memcpy(out, state->data + state->pos, n);
  state->pos += n;
}

// Owns libpng's structs.
struct PngHandles {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~PngHandles() { png_destroy_read_struct(&png, info ? &info : nullptr, nullptr); }
};

// Phase 1: the header, with the transforms to grey, BGR or BGRA, 8 or 16-bit. Returns
// false on a libpng error (message in state.error).
bool PngReadInfo(PngHandles& h, png_uint_32* width, png_uint_32* height, int* channels,
                 int* bit_depth) {
  if (setjmp(png_jmpbuf(h.png))) return false;
  png_read_info(h.png, h.info);
  int color_type = 0;
  int interlace = 0;
  png_get_IHDR(h.png, h.info, width, height, bit_depth, &color_type, &interlace, nullptr, nullptr);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(h.png);
  if (color_type == PNG_COLOR_TYPE_GRAY && *bit_depth < 8) png_set_expand_gray_1_2_4_to_8(h.png);
  const bool transparency = png_get_valid(h.png, h.info, PNG_INFO_tRNS) != 0;
  if (transparency) png_set_tRNS_to_alpha(h.png);
  // Alpha comes as BGRA, grey + alpha too (as OpenCV reads it).
  if ((color_type & PNG_COLOR_MASK_ALPHA) || transparency) png_set_gray_to_rgb(h.png);
  if (*bit_depth == 16) png_set_swap(h.png);
  if (color_type & PNG_COLOR_MASK_COLOR) png_set_bgr(h.png);
  png_set_interlace_handling(h.png);
  png_read_update_info(h.png, h.info);
  *channels = png_get_channels(h.png, h.info);
  *bit_depth = png_get_bit_depth(h.png, h.info);
  return true;
}

// Phase 2: the pixels into `rows`, then the chunks after them (so a cut file is noticed).
bool PngReadPixels(PngHandles& h, png_bytep* rows) {
  if (setjmp(png_jmpbuf(h.png))) return false;
  png_read_image(h.png, rows);
  png_read_end(h.png, nullptr);
  return true;
}

cv::Mat DecodePng(const fs::path& path, const std::string& what,
                  const std::vector<uint8_t>& bytes) {
  PngState state;
  state.data = bytes.data();
  state.size = bytes.size();
  PngHandles h;
  h.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &state, PngOnError, PngOnWarning);
  if (h.png) h.info = png_create_info_struct(h.png);
  if (!h.png || !h.info) throw Error(path.string() + ": cannot read " + what + " (out of memory)");
  png_set_read_fn(h.png, &state, PngOnRead);
  png_uint_32 width = 0, height = 0;
  int channels = 0, bit_depth = 0;
  if (!PngReadInfo(h, &width, &height, &channels, &bit_depth)) {
    throw Error(path.string() + ": cannot read " + what + " (corrupt PNG: " + state.error + ")");
  }
  CheckImageSize(width, height, path.string() + ": " + what);
  if ((channels != 1 && channels != 3 && channels != 4) || (bit_depth != 8 && bit_depth != 16)) {
    throw Error(path.string() + ": cannot read " + what + " (unsupported PNG layout)");
  }
  cv::Mat mat(static_cast<int>(height), static_cast<int>(width),
              CV_MAKETYPE(bit_depth == 16 ? CV_16U : CV_8U, channels));
  std::vector<png_bytep> rows(height);
  for (png_uint_32 y = 0; y < height; ++y) rows[y] = mat.ptr<png_byte>(static_cast<int>(y));
  if (!PngReadPixels(h, rows.data())) {
    throw Error(path.string() + ": cannot read " + what +
                " (corrupt or truncated PNG: " + state.error + ")");
  }
  if (state.warning[0] != '\0') spdlog::debug("{}: libpng: {}", path.string(), state.warning);
  return mat;
}

// ---- JPEG (libjpeg, warnings about missing or corrupt data are errors) ----

struct JpegError {
  jpeg_error_mgr mgr;
  jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = {};
  char warning[JMSG_LENGTH_MAX] = {};
};

void JpegOnError(j_common_ptr cinfo) {
  auto* error = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, error->message);
  std::longjmp(error->jump, 1);
}

// Warnings (level -1) that mean the image data is missing or damaged become errors; the others
// and the trace messages are kept for the debug log, never printed.
void JpegOnMessage(j_common_ptr cinfo, int level) {
  auto* error = reinterpret_cast<JpegError*>(cinfo->err);
  if (level >= 0) return;
  const int code = cinfo->err->msg_code;
  if (code == JWRN_JPEG_EOF || code == JWRN_HIT_MARKER || code == JWRN_MUST_RESYNC ||
      code == JWRN_NOT_SEQUENTIAL || code == JWRN_HUFF_BAD_CODE || code == JWRN_BOGUS_PROGRESSION) {
    (*cinfo->err->format_message)(cinfo, error->message);
    std::longjmp(error->jump, 1);
  }
  (*cinfo->err->format_message)(cinfo, error->warning);
}

void JpegOnOutput(j_common_ptr) {}

struct JpegHandle {
  jpeg_decompress_struct cinfo{};
  bool created = false;
  ~JpegHandle() {
    if (created) jpeg_destroy_decompress(&cinfo);
  }
};

// Points `h`'s error manager at `error` with the handlers above (nothing printed, no exit).
void InstallJpegHandlers(JpegHandle& h, JpegError& error) {
  h.cinfo.err = jpeg_std_error(&error.mgr);
  error.mgr.error_exit = JpegOnError;
  error.mgr.emit_message = JpegOnMessage;
  error.mgr.output_message = JpegOnOutput;
}

bool JpegReadInfo(JpegHandle& h, JpegError& error, const std::vector<uint8_t>& bytes) {
  if (setjmp(error.jump)) return false;
  jpeg_create_decompress(&h.cinfo);
  h.created = true;
  jpeg_mem_src(&h.cinfo, bytes.data(), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&h.cinfo, TRUE);
  return true;
}

bool JpegStart(JpegHandle& h, JpegError& error) {
  if (setjmp(error.jump)) return false;
  const J_COLOR_SPACE in = h.cinfo.jpeg_color_space;
  h.cinfo.out_color_space = in == JCS_GRAYSCALE                  ? JCS_GRAYSCALE
                            : (in == JCS_CMYK || in == JCS_YCCK) ? JCS_CMYK
                                                                 : JCS_EXT_BGR;
  jpeg_start_decompress(&h.cinfo);
  return true;
}

bool JpegReadPixels(JpegHandle& h, JpegError& error, uint8_t* const* rows) {
  if (setjmp(error.jump)) return false;
  while (h.cinfo.output_scanline < h.cinfo.output_height) {
    JSAMPROW row = rows[h.cinfo.output_scanline];
    jpeg_read_scanlines(&h.cinfo, &row, 1);
  }
  jpeg_finish_decompress(&h.cinfo);
  return true;
}

cv::Mat DecodeJpeg(const fs::path& path, const std::string& what,
                   const std::vector<uint8_t>& bytes) {
  JpegError error;
  JpegHandle h;
  InstallJpegHandlers(h, error);
  const std::string prefix = path.string() + ": cannot read " + what;
  if (!JpegReadInfo(h, error, bytes)) {
    throw Error(prefix + " (corrupt JPEG: " + error.message + ")");
  }
  CheckImageSize(h.cinfo.image_width, h.cinfo.image_height, path.string() + ": " + what);
  if (!JpegStart(h, error)) throw Error(prefix + " (corrupt JPEG: " + error.message + ")");
  const int width = static_cast<int>(h.cinfo.output_width);
  const int height = static_cast<int>(h.cinfo.output_height);
  const int components = h.cinfo.output_components;
  if (components != 1 && components != 3 && components != 4) {
    throw Error(prefix + " (unsupported JPEG colour layout)");
  }
  cv::Mat decoded(height, width, CV_8UC(components));
  std::vector<uint8_t*> rows(static_cast<size_t>(height));
  for (int y = 0; y < height; ++y) rows[static_cast<size_t>(y)] = decoded.ptr<uint8_t>(y);
  if (!JpegReadPixels(h, error, rows.data())) {
    throw Error(prefix + " (corrupt or truncated JPEG: " + error.message + ")");
  }
  if (error.warning[0] != '\0') spdlog::debug("{}: libjpeg: {}", path.string(), error.warning);
  if (components != 4) return decoded;
  // CMYK as Adobe writes it (inverted): R = C * K / 255, and so on.
  cv::Mat bgr(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    const uint8_t* in = decoded.ptr<uint8_t>(y);
    uint8_t* out = bgr.ptr<uint8_t>(y);
    for (int x = 0; x < width; ++x, in += 4, out += 3) {
      const int k = in[3];
      out[0] = static_cast<uint8_t>(in[2] * k / 255);
      out[1] = static_cast<uint8_t>(in[1] * k / 255);
      out[2] = static_cast<uint8_t>(in[0] * k / 255);
    }
  }
  return bgr;
}

// ---- Header-only readers of the formats OpenCV decodes ----

void TiffSilent(const char*, const char*, va_list) {}

ImageHeader TiffHeader(const fs::path& path, const std::string& what) {
  TIFFSetErrorHandler(TiffSilent);
  TIFFSetWarningHandler(TiffSilent);
  TIFF* tiff = TIFFOpen(path.c_str(), "r");
  if (tiff == nullptr) BadHeader(path, what, ImageFormat::kTiff, "unreadable directory");
  uint32_t width = 0, height = 0;
  const bool ok = TIFFGetField(tiff, TIFFTAG_IMAGEWIDTH, &width) == 1 &&
                  TIFFGetField(tiff, TIFFTAG_IMAGELENGTH, &height) == 1;
  uint16_t bits = 8;  // The TIFF default when the tag is absent is 1; colour files carry it.
  if (TIFFGetField(tiff, TIFFTAG_BITSPERSAMPLE, &bits) != 1) bits = 8;
  TIFFClose(tiff);
  if (!ok) BadHeader(path, what, ImageFormat::kTiff, "no image size");
  return {ImageFormat::kTiff, width, height, bits};
}

// OpenEXR: magic, version, then attributes (name\0 type\0 int32 size, value) up to an empty name;
// the size is the first part's "dataWindow" (box2i: xmin ymin xmax ymax). Every attribute must fit
// in the bytes read (the first MiB), so the decoder is never asked to allocate more than the file
// holds.
ImageHeader ExrHeader(const fs::path& path, const std::string& what,
                      const std::vector<uint8_t>& b) {
  size_t pos = 8;
  const auto read_string = [&](std::string* out) {
    const size_t start = pos;
    while (pos < b.size() && b[pos] != 0 && pos - start < 256) ++pos;
    if (pos >= b.size() || b[pos] != 0) BadHeader(path, what, ImageFormat::kExr, "cut short");
    out->assign(reinterpret_cast<const char*>(b.data() + start), pos - start);
    ++pos;
  };
  std::optional<ImageHeader> header;
  while (true) {
    std::string name, type;
    read_string(&name);
    if (name.empty()) break;
    read_string(&type);
    if (b.size() - pos < 4) BadHeader(path, what, ImageFormat::kExr, "cut short");
    const int32_t size = LittleEndian32(b.data() + pos);
    pos += 4;
    if (size < 0 || static_cast<size_t>(size) > b.size() - pos) {
      BadHeader(path, what, ImageFormat::kExr, "attribute '" + name + "' is cut short");
    }
    if (name == "dataWindow") {
      if (type != "box2i" || size != 16) {
        BadHeader(path, what, ImageFormat::kExr, "dataWindow is not a box2i");
      }
      const int64_t x0 = LittleEndian32(b.data() + pos), y0 = LittleEndian32(b.data() + pos + 4);
      const int64_t x1 = LittleEndian32(b.data() + pos + 8),
                    y1 = LittleEndian32(b.data() + pos + 12);
      header = ImageHeader{ImageFormat::kExr, x1 - x0 + 1, y1 - y0 + 1, 32};
    }
    pos += static_cast<size_t>(size);
  }
  if (!header) BadHeader(path, what, ImageFormat::kExr, "no dataWindow");
  return *header;
}

// Radiance HDR: "#?..." lines up to an empty one, then the resolution "-Y H +X W" (or another
// orientation; the count of the first axis is that of the scanlines).
ImageHeader HdrHeader(const fs::path& path, const std::string& what,
                      const std::vector<uint8_t>& b) {
  size_t pos = 0;
  const auto next_line = [&]() -> std::optional<std::string> {
    const size_t start = pos;
    while (pos < b.size() && b[pos] != '\n' && pos - start < 4096) ++pos;
    if (pos >= b.size() || b[pos] != '\n') return std::nullopt;
    return std::string(reinterpret_cast<const char*>(b.data() + start), pos++ - start);
  };
  for (int lines = 0;; ++lines) {
    const std::optional<std::string> line = next_line();
    if (!line || lines > 1000) BadHeader(path, what, ImageFormat::kHdr, "cut short");
    if (line->empty()) break;
  }
  const std::optional<std::string> resolution = next_line();
  char a1 = 0, a2 = 0, b1 = 0, b2 = 0, tail = 0;
  long n1 = 0, n2 = 0;
  if (!resolution || std::sscanf(resolution->c_str(), "%c%c %ld %c%c %ld%c", &a1, &a2, &n1, &b1,
                                 &b2, &n2, &tail) != 6) {
    BadHeader(path, what, ImageFormat::kHdr, "no resolution line");
  }
  if (a2 == 'Y') return {ImageFormat::kHdr, n2, n1, 32};
  return {ImageFormat::kHdr, n1, n2, 32};
}

ImageHeader HeaderOf(const fs::path& path, const std::string& what, ImageFormat format,
                     const std::vector<uint8_t>& b) {
  switch (format) {
    case ImageFormat::kPng: {
      if (b.size() < 24 || std::memcmp(b.data() + 12, "IHDR", 4) != 0) {
        BadHeader(path, what, format, "no IHDR chunk");
      }
      if (b.size() < 25) BadHeader(path, what, format, "IHDR chunk cut short");
      return {format, BigEndian32(b.data() + 16), BigEndian32(b.data() + 20), b[24]};
    }
    case ImageFormat::kJpeg: {
      JpegError error;
      JpegHandle h;
      InstallJpegHandlers(h, error);
      if (!JpegReadInfo(h, error, b)) BadHeader(path, what, format, error.message);
      return {format, h.cinfo.image_width, h.cinfo.image_height, h.cinfo.data_precision};
    }
    case ImageFormat::kWebp: {
      int width = 0, height = 0;
      if (!WebPGetInfo(b.data(), b.size(), &width, &height)) {
        BadHeader(path, what, format, "no frame header");
      }
      return {format, width, height};
    }
    case ImageFormat::kTiff:
      return TiffHeader(path, what);
    case ImageFormat::kExr:
      return ExrHeader(path, what, b);
    case ImageFormat::kHdr:
      return HdrHeader(path, what, b);
  }
  EL_UNREACHABLE();
}

ImageFormat SniffOrThrow(const fs::path& path, const std::string& what,
                         const std::vector<uint8_t>& bytes) {
  const std::optional<ImageFormat> format = Sniff(bytes);
  if (!format) {
    throw Error(path.string() + ": cannot read " + what +
                (bytes.empty() ? std::string(" (the file is empty)")
                               : std::string(" (not a PNG, JPEG, WebP, TIFF, OpenEXR or Radiance "
                                             "HDR file)")));
  }
  return *format;
}

// cv::imread with what OpenCV 4.6 prints on std::cerr about a failing decoder ("imread_(...):
// can't read header: ...") captured into `printed` instead of reaching the terminal. The capture
// swaps std::cerr's buffer, so decodes through here are serialised.
cv::Mat ImreadQuietly(const fs::path& path, std::string* printed) {
  static std::mutex mutex;
  const std::lock_guard<std::mutex> lock(mutex);
  std::ostringstream captured;
  struct Restore {
    std::streambuf* previous;
    ~Restore() { std::cerr.rdbuf(previous); }
  } restore{std::cerr.rdbuf(captured.rdbuf())};
  cv::Mat mat = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  *printed = captured.str();
  return mat;
}

}  // namespace

const char* ImageFormatName(ImageFormat format) {
  switch (format) {
    case ImageFormat::kPng:
      return "PNG";
    case ImageFormat::kJpeg:
      return "JPEG";
    case ImageFormat::kWebp:
      return "WebP";
    case ImageFormat::kTiff:
      return "TIFF";
    case ImageFormat::kExr:
      return "OpenEXR";
    case ImageFormat::kHdr:
      return "Radiance HDR";
  }
  return "unknown";
}

ImageHeader ReadImageHeader(const fs::path& path, const std::string& what) {
  CheckInputFile(path, what);
  const std::vector<uint8_t> head = ReadBytes(path, what, kHeaderBytes);
  const ImageHeader header = HeaderOf(path, what, SniffOrThrow(path, what, head), head);
  CheckImageSize(header.width, header.height, path.string() + ": " + what);
  return header;
}

cv::Mat DecodeImageFile(const fs::path& path, const std::string& what) {
  CheckInputFile(path, what);
  // The first MiB gives the header; PNG and JPEG are decoded from memory, so a file that fits in
  // it is read only once.
  std::vector<uint8_t> bytes = ReadBytes(path, what, kHeaderBytes);
  const ImageHeader header = HeaderOf(path, what, SniffOrThrow(path, what, bytes), bytes);
  CheckImageSize(header.width, header.height, path.string() + ": " + what);
  const std::string prefix = path.string() + ": cannot read " + what;
  cv::Mat mat;
  try {
    if (header.format == ImageFormat::kPng || header.format == ImageFormat::kJpeg) {
      if (bytes.size() == kHeaderBytes) bytes = ReadBytes(path, what);  // The rest of the file.
      mat = header.format == ImageFormat::kPng ? DecodePng(path, what, bytes)
                                               : DecodeJpeg(path, what, bytes);
    } else {
      std::string printed;
      mat = ImreadQuietly(path, &printed);
      if (mat.empty() && !printed.empty()) {
        throw Error(prefix + " (" + ImageFormatName(header.format) +
                    " decoder: " + OneLine(printed) + ")");
      }
    }
  } catch (const cv::Exception& e) {
    throw Error(prefix + " (" + ImageFormatName(header.format) + " decoder: " + e.func + ")");
  } catch (const std::bad_alloc&) {
    throw Error(prefix + ": out of memory decoding " + std::to_string(header.width) + "x" +
                std::to_string(header.height) + " pixels");
  }
  if (mat.empty()) {
    throw Error(prefix + " (corrupt or truncated " + ImageFormatName(header.format) + " file)");
  }
  if (mat.cols != header.width || mat.rows != header.height) {
    throw Error(prefix + " (the " + ImageFormatName(header.format) + " header and data disagree)");
  }
  return mat;
}

}  // namespace eyelevel
