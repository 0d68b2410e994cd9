#include "eyelevel/serve/static_server.h"

#include <errno.h>
#include <httplib.h>
#include <netdb.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <functional>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <string_view>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "eyelevel/util/error.h"
#include "eyelevel/util/log.h"

namespace eyelevel {
namespace fs = std::filesystem;
namespace {

// Manifests are looked for at most this many folder levels below the scenes folder.
constexpr int kMaxManifestDepth = 3;
// Larger *.json files are not manifests (they are small); they are not parsed for the listing.
constexpr uintmax_t kMaxManifestBytes = 16u << 20;
// Bytes read from disk and handed to the socket per step when streaming a file.
constexpr size_t kChunkBytes = 256u << 10;
// Longest scene name listed in /scenes/index.json, in characters (code points).
constexpr size_t kMaxSceneNameChars = 120;

// Limits of the connection handling (ServeOptions holds the adjustable ones).
// A request head (request line and headers) larger than this is refused: 414 while the request
// line is still unfinished, else 431.
constexpr size_t kMaxHeadBytes = 32u << 10;
// Range header lines longer than this are dropped before httplib parses them (RFC 9110 lets a
// server ignore Range): its std::regex parser recurses once per range and runs out of stack on a
// few thousand. 16 ranges of large offsets fit easily.
constexpr size_t kMaxRangeHeaderBytes = 512;
// Most byte ranges served in one response, after merging; a request for more gets the whole file.
constexpr size_t kMaxRanges = 16;
// Requests answered on one connection before the server closes it.
constexpr int kMaxRequestsPerConnection = 100;
// After a refusal or a connection's last response, its input is drained (and dropped) this long
// before the socket closes, so the client reads the response instead of a reset.
constexpr auto kLinger = std::chrono::milliseconds(1000);
// Stop() lets the responses in progress run this long before cutting them off.
constexpr auto kStopGrace = std::chrono::milliseconds(1000);
// File descriptors left to everything but connections (the files served, logs, the listener).
constexpr int kReservedFds = 64;
// Connections accepted per wake-up of the front thread, so reading the others is not starved.
constexpr int kAcceptBatch = 64;
// Accepting pauses this long after accept() fails for lack of resources.
constexpr auto kAcceptPause = std::chrono::milliseconds(100);

using Clock = std::chrono::steady_clock;

bool HasIndex(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "index.html", ec);
}

constexpr char kBuildViewer[] =
    "build it with `make viewer` (or `cd web && npm ci && npm run build`)";

Error ViewerWithoutIndex(const fs::path& dir) {
  return Error("viewer folder " + dir.string() +
               ": index.html not found there (not a built viewer; " + kBuildViewer + ")");
}

fs::path ExecutableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

std::string LowerExtension(const fs::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// True when `path` is `root` or lies below it, compared component by component (so /a/bc is not
// inside /a/b). Both are canonical.
bool IsWithin(const fs::path& root, const fs::path& path) {
  auto p = path.begin();
  for (auto r = root.begin(); r != root.end(); ++r, ++p) {
    if (r->empty()) continue;  // a trailing separator of the root
    if (p == path.end() || *p != *r) return false;
  }
  return true;
}

// `path` with symlinks resolved, when that resolves inside `root` (canonical).
std::optional<fs::path> ResolveWithin(const fs::path& root, const fs::path& path) {
  std::error_code ec;
  fs::path real = fs::weakly_canonical(path, ec);
  if (ec || !IsWithin(root, real)) return std::nullopt;
  return real;
}

// The decoded path segments of a request target, or the HTTP status refusing it.
struct ParsedTarget {
  int status = 200;
  std::vector<std::string> segments;
};

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// Splits the raw request target (path, then an optional ?query) into percent-decoded segments.
// 400 for a malformed target: not starting with '/', a bad %-escape, an encoded '/' (%2f), a
// backslash (raw or %5c), a NUL or another control byte. 404 for a "." or ".." segment, raw or
// encoded (%2e%2e): browsers resolve those before sending, so only a traversal attempt has them.
// Empty segments ("//") are dropped.
ParsedTarget ParseTarget(std::string_view target) {
  const std::string_view path = target.substr(0, target.find_first_of("?#"));
  if (path.empty() || path.front() != '/') return {400, {}};
  ParsedTarget parsed;
  std::string segment;
  for (size_t i = 0; i <= path.size(); ++i) {
    if (i == path.size() || path[i] == '/') {
      if (segment == "." || segment == "..") return {404, {}};
      if (!segment.empty()) parsed.segments.push_back(std::move(segment));
      segment.clear();
      continue;
    }
    char c = path[i];
    if (c == '%') {
      const int high = i + 2 < path.size() ? HexValue(path[i + 1]) : -1;
      const int low = i + 2 < path.size() ? HexValue(path[i + 2]) : -1;
      if (high < 0 || low < 0) return {400, {}};
      c = static_cast<char>(high * 16 + low);
      if (c == '/') return {400, {}};
      i += 2;
    }
    const auto byte = static_cast<unsigned char>(c);
    if (c == '\\' || byte < 0x20 || byte == 0x7f) return {400, {}};
    segment += c;
  }
  return parsed;
}

// The regular file that segments[first..] name below `root` (canonical), unless there is none or
// it resolves (through symlinks) outside `root`.
std::optional<fs::path> FileUnder(const fs::path& root, const std::vector<std::string>& segments,
                                  size_t first) {
  fs::path path = root;
  for (size_t i = first; i < segments.size(); ++i) path /= segments[i];
  const std::optional<fs::path> real = ResolveWithin(root, path);
  std::error_code ec;
  if (!real || !fs::is_regular_file(*real, ec)) return std::nullopt;
  return real;
}

// %-encodes every byte of a relative path but unreserved characters and '/'.
std::string EncodeUrlPath(const std::string& path) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (const char c : path) {
    const auto byte = static_cast<unsigned char>(c);
    if (std::isalnum(byte) || c == '-' || c == '.' || c == '_' || c == '~' || c == '/') {
      out += c;
    } else {
      out += '%';
      out += kHex[byte >> 4];
      out += kHex[byte & 15];
    }
  }
  return out;
}

// A request target with control bytes replaced, safe to print on a terminal.
std::string Printable(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte == 0x7f) c = '?';
  }
  return out;
}

// "HOST:PORT" as written in a URL (IPv6 literals in brackets).
std::string HostPort(const std::string& host, int port) {
  const bool ipv6 = host.find(':') != std::string::npos;
  return (ipv6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

// The reason phrase of the statuses this server answers with: "not found" for 404.
const char* StatusReason(int status) {
  return status == 400   ? "bad request"
         : status == 404 ? "not found"
         : status == 405 ? "method not allowed"
         : status == 408 ? "request timeout"
         : status == 414 ? "uri too long"
         : status == 416 ? "range not satisfiable"
         : status == 431 ? "request header fields too large"
         : status == 503 ? "service unavailable"
                         : "internal server error";
}

// The body of an error response: "404 not found\n".
std::string ErrorBody(int status) {
  return std::to_string(status) + " " + StatusReason(status) + "\n";
}

void SetError(httplib::Response& res, int status) {
  res.status = status;
  res.set_content(ErrorBody(status), "text/plain; charset=utf-8");
}

// True when the request carries a body. This server never reads one, so the connection cannot
// carry another request after it.
bool HasBody(const httplib::Request& req) {
  return req.has_header("Transfer-Encoding") ||
         (req.has_header("Content-Length") && req.get_header_value("Content-Length") != "0");
}

// Streams one open file to the socket in chunks, from any offset (Range requests), so a large
// GLB is read once and never held in memory whole. Used from one request's thread only.
class FileChunks {
 public:
  FileChunks(const fs::path& file, uintmax_t size) : in_(file, std::ios::binary), size_(size) {}

  bool is_open() const { return in_.is_open(); }

  bool Send(size_t offset, size_t length, httplib::DataSink& sink) {
    if (offset >= size_) return false;
    const size_t n = std::min({length, static_cast<size_t>(size_ - offset), kChunkBytes});
    if (buffer_.empty()) buffer_.resize(kChunkBytes);
    if (offset != position_) {
      in_.clear();
      in_.seekg(static_cast<std::streamoff>(offset));
    }
    in_.read(buffer_.data(), static_cast<std::streamsize>(n));
    if (in_.gcount() != static_cast<std::streamsize>(n)) return false;  // the file shrank
    position_ = offset + n;
    return sink.write(buffer_.data(), n);
  }

 private:
  std::ifstream in_;
  uintmax_t size_;
  size_t position_ = 0;
  std::vector<char> buffer_;
};

// What a Range request gets.
enum class RangeAnswer {
  kParts,          // the (normalised) ranges, 206
  kWhole,          // the whole file, 200: too many ranges
  kUnsatisfiable,  // 416: no range overlaps the file
};

// Normalises the byte ranges of a Range request for a file of `size` bytes: each is clamped to
// the file, those outside it are dropped, and the rest are sorted and merged where they overlap
// or touch (RFC 9110 allows coalescing), so no byte is sent twice.
// `ranges` is left empty unless the answer is kParts (at most kMaxRanges ranges).
RangeAnswer NormalizeRanges(httplib::Ranges& ranges, uintmax_t size) {
  const auto last_byte = static_cast<ssize_t>(size) - 1;
  httplib::Ranges kept;
  for (auto [first, last] : ranges) {
    if (first < 0) {  // "-N": the last N bytes
      if (last <= 0) continue;
      kept.emplace_back(std::max<ssize_t>(0, last_byte + 1 - last), last_byte);
    } else if (first <= last_byte && (last < 0 || last >= first)) {
      kept.emplace_back(first, last < 0 ? last_byte : std::min(last, last_byte));
    }
  }
  ranges.clear();
  std::sort(kept.begin(), kept.end());
  httplib::Ranges merged;
  for (const auto& [first, last] : kept) {
    if (!merged.empty() && first <= merged.back().second + 1) {
      merged.back().second = std::max(merged.back().second, last);
    } else {
      merged.emplace_back(first, last);
    }
  }
  if (merged.empty()) return RangeAnswer::kUnsatisfiable;
  if (merged.size() > kMaxRanges) return RangeAnswer::kWhole;
  ranges = std::move(merged);
  return RangeAnswer::kParts;
}

// The body of a 206 response, streamed in order: byte ranges of a file and, around them, the
// multipart framing (RFC 9110 section 14.6). Used from one request's thread only.
class PartialBody {
 public:
  explicit PartialBody(std::shared_ptr<FileChunks> file) : file_(std::move(file)) {}

  // Appends framing text.
  void AddText(std::string text) {
    if (text.empty()) return;
    const size_t length = text.size();
    pieces_.push_back({size_, length, std::move(text), 0});
    size_ += length;
  }
  // Appends `count` bytes of the file from offset `first` on.
  void AddFileBytes(size_t first, size_t count) {
    pieces_.push_back({size_, count, {}, first});
    size_ += count;
  }
  // Bytes in all.
  size_t size() const { return size_; }

  // Sends up to `length` bytes from `offset` on (an httplib content provider).
  bool Send(size_t offset, size_t length, httplib::DataSink& sink) {
    if (offset >= size_) return false;
    const auto next = std::upper_bound(pieces_.begin(), pieces_.end(), offset,
                                       [](size_t at, const Piece& p) { return at < p.begin; });
    const Piece& piece = *(next - 1);  // pieces_[0] begins at 0
    const size_t into = offset - piece.begin;
    const size_t n = std::min(length, piece.length - into);
    return piece.text.empty() ? file_->Send(piece.file_offset + into, n, sink)
                              : sink.write(piece.text.data() + into, n);
  }

 private:
  struct Piece {
    size_t begin;        // where it starts in the body
    size_t length;       // its bytes
    std::string text;    // the framing; empty for file bytes
    size_t file_offset;  // file bytes: where they start in the file
  };
  std::shared_ptr<FileChunks> file_;
  std::vector<Piece> pieces_;
  size_t size_ = 0;
};

// A multipart boundary: random, so it does not occur in the parts.
std::string MultipartBoundary() {
  thread_local std::mt19937_64 random(std::random_device{}());
  static constexpr char kHex[] = "0123456789abcdef";
  std::string boundary = "eyelevel-byteranges-";
  for (uint64_t bits = random(), i = 0; i < 16; ++i, bits >>= 4) boundary += kHex[bits & 15];
  return boundary;
}

// Answers 206 with the normalised `ranges` of a file of `size` bytes: one range as is, several as
// multipart/byteranges. (httplib's own multipart writer states the file size as 0.)
void ServeRanges(std::shared_ptr<FileChunks> chunks, const httplib::Ranges& ranges, uintmax_t size,
                 const std::string& type, httplib::Response& res) {
  auto body = std::make_shared<PartialBody>(std::move(chunks));
  const auto content_range = [size](const std::pair<ssize_t, ssize_t>& range) {
    return "bytes " + std::to_string(range.first) + "-" + std::to_string(range.second) + "/" +
           std::to_string(size);
  };
  const auto bytes = [](const std::pair<ssize_t, ssize_t>& range) {
    return static_cast<size_t>(range.second - range.first + 1);
  };
  std::string content_type = type;
  if (ranges.size() == 1) {
    res.set_header("Content-Range", content_range(ranges.front()));
    body->AddFileBytes(static_cast<size_t>(ranges.front().first), bytes(ranges.front()));
  } else {
    const std::string boundary = MultipartBoundary();
    content_type = "multipart/byteranges; boundary=" + boundary;
    for (const auto& range : ranges) {
      body->AddText("--" + boundary + "\r\nContent-Type: " + type +
                    "\r\nContent-Range: " + content_range(range) + "\r\n\r\n");
      body->AddFileBytes(static_cast<size_t>(range.first), bytes(range));
      body->AddText("\r\n");
    }
    body->AddText("--" + boundary + "--\r\n");
  }
  res.status = 206;
  res.set_content_provider(body->size(), content_type,
                           [body](size_t offset, size_t length, httplib::DataSink& sink) {
                             return body->Send(offset, length, sink);
                           });
}

// Answers with the file's bytes, streamed, or the byte ranges of `requested` (the Range header as
// httplib parsed it: empty when there was none).
void ServeFile(const fs::path& file, const httplib::Ranges& requested, httplib::Response& res) {
  std::error_code ec;
  const uintmax_t size = fs::file_size(file, ec);
  auto chunks = std::make_shared<FileChunks>(file, size);
  if (ec || !chunks->is_open()) {
    spdlog::debug("cannot open {}", file.string());
    SetError(res, 404);
    return;
  }
  const std::string type = ContentTypeFor(file);
  if (!requested.empty()) {
    httplib::Ranges ranges = requested;
    switch (NormalizeRanges(ranges, size)) {
      case RangeAnswer::kUnsatisfiable:
        SetError(res, 416);
        res.set_header("Content-Range", "bytes */" + std::to_string(size));
        return;
      case RangeAnswer::kParts:
        ServeRanges(std::move(chunks), ranges, size, type, res);
        return;
      case RangeAnswer::kWhole:
        break;
    }
  }
  if (size == 0) {
    res.set_content("", type);
    return;
  }
  res.set_content_provider(static_cast<size_t>(size), type,
                           [chunks](size_t offset, size_t length, httplib::DataSink& sink) {
                             return chunks->Send(offset, length, sink);
                           });
}

// Scene names ------------------------------------------------------------------------------------

constexpr char32_t kReplacementChar = 0xfffd;

// Decodes the UTF-8 character of `text` at `i` and moves `i` past it. An invalid or truncated
// sequence, an overlong form or a surrogate gives U+FFFD and skips one byte.
char32_t NextCodePoint(std::string_view text, size_t& i) {
  const auto lead = static_cast<unsigned char>(text[i]);
  if (lead < 0x80) {
    ++i;
    return lead;
  }
  // By lead byte: the sequence's length, the lead's payload bits, the smallest code point.
  struct Form {
    size_t length;
    char32_t bits;
    char32_t smallest;
  };
  const Form form = lead < 0xc2    ? Form{0, 0, 0}  // continuation byte or overlong form
                    : lead <= 0xdf ? Form{2, 0x1f, 0x80}
                    : lead <= 0xef ? Form{3, 0x0f, 0x800}
                    : lead <= 0xf4 ? Form{4, 0x07, 0x10000}
                                   : Form{0, 0, 0};
  bool valid = form.length != 0 && i + form.length <= text.size();
  char32_t code = lead & form.bits;
  for (size_t k = 1; valid && k < form.length; ++k) {
    const auto next = static_cast<unsigned char>(text[i + k]);
    valid = (next & 0xc0u) == 0x80u;
    code = (code << 6) | (next & 0x3fu);
  }
  valid = valid && code >= form.smallest && code <= 0x10ffff && (code < 0xd800 || code > 0xdfff);
  i += valid ? form.length : 1;
  return valid ? code : kReplacementChar;
}

void AppendUtf8(char32_t code, std::string& out) {
  const auto put = [&out](char32_t byte) { out += static_cast<char>(byte); };
  if (code < 0x80) {
    put(code);
    return;
  }
  static constexpr char32_t kLeadMarks[] = {0, 0xc0, 0xe0, 0xf0};  // by continuation bytes
  const int continuation = code < 0x800 ? 1 : code < 0x10000 ? 2 : 3;
  put(kLeadMarks[continuation] | (code >> (6 * continuation)));
  for (int k = continuation - 1; k >= 0; --k) put(0x80 | ((code >> (6 * k)) & 0x3f));
}

// A scene name as the listing shows it (see SceneIndexJson): valid UTF-8 without control or
// bidirectional-override characters, single spaces, at most kMaxSceneNameChars characters.
std::string CleanSceneName(std::string_view raw) {
  std::string out;
  size_t chars = 0;
  bool space = false;  // a space is due before the next character
  for (size_t i = 0; i < raw.size() && chars < kMaxSceneNameChars;) {
    const char32_t code = NextCodePoint(raw, i);
    const bool blank = code == ' ' || (code >= '\t' && code <= '\r') || code == 0x2028 ||
                       code == 0x2029;  // spaces, tabs, line and paragraph breaks
    const bool hidden = code < 0x20 || (code >= 0x7f && code < 0xa0) ||  // C0, DEL, C1 controls
                        (code >= 0x202a && code <= 0x202e) ||  // bidi embeddings, overrides
                        (code >= 0x2066 && code <= 0x2069);    // bidi isolates
    if (blank) {
      space = !out.empty();
      continue;
    }
    if (hidden) continue;
    if (space) {
      if (chars + 1 >= kMaxSceneNameChars) break;  // never end on the space
      out += ' ';
      ++chars;
      space = false;
    }
    AppendUtf8(code, out);
    ++chars;
  }
  return out;
}

// `json` with '<', '>' and '&' written as \u escapes (outside strings JSON has none of them), so
// the text stays inert should a browser ever take it for HTML.
std::string HtmlSafeJson(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (const char c : json) {
    switch (c) {
      case '<':
        out += "\\u003c";
        break;
      case '>':
        out += "\\u003e";
        break;
      case '&':
        out += "\\u0026";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace

void ServeOptions::Check() const {
  std::error_code ec;
  if (scenes_dir.empty()) throw Error("serve: no scenes folder given");
  if (!fs::exists(scenes_dir, ec)) {
    throw Error("scenes folder " + scenes_dir.string() + ": not found");
  }
  if (!fs::is_directory(scenes_dir, ec)) {
    throw Error("scenes folder " + scenes_dir.string() + ": not a folder");
  }
  if (!viewer_dir.empty() && !HasIndex(viewer_dir)) throw ViewerWithoutIndex(viewer_dir);
  if (host.empty()) throw Error("--host: empty address");
  if (port < 0 || port > 65535) {
    throw Error("--port " + std::to_string(port) + ": not a TCP port (0-65535)");
  }
  const auto check_positive = [](const char* name, int value) {
    if (value <= 0) {
      throw Error(std::string("serve: ") + name + " " + std::to_string(value) +
                  ": must be positive");
    }
  };
  check_positive("head_timeout_ms", head_timeout_ms);
  check_positive("io_timeout_ms", io_timeout_ms);
  check_positive("max_connections", max_connections);
  if (threads < 0) {
    throw Error("serve: threads " + std::to_string(threads) + ": must not be negative");
  }
}

fs::path FindViewerDir(const fs::path& explicit_dir) {
  // An explicit choice is used as given.
  if (!explicit_dir.empty()) {
    if (HasIndex(explicit_dir)) return explicit_dir;
    throw ViewerWithoutIndex(explicit_dir);
  }
  if (const char* env = std::getenv("EYELEVEL_VIEWER_DIR"); env != nullptr && *env != '\0') {
    if (HasIndex(env)) return env;
    throw Error(std::string("EYELEVEL_VIEWER_DIR=") + env + ": index.html not found there");
  }
  std::vector<fs::path> candidates;
  if (const fs::path exe_dir = ExecutableDir(); !exe_dir.empty()) {
    candidates.push_back(exe_dir / ".." / "web" / "dist");
    candidates.push_back(exe_dir / ".." / ".." / "web" / "dist");
    candidates.push_back(exe_dir / ".." / ".." / ".." / "web" / "dist");
  }
#ifdef EYELEVEL_SOURCE_DIR
  candidates.push_back(fs::path(EYELEVEL_SOURCE_DIR) / "web" / "dist");
#endif
  std::string tried;
  std::vector<fs::path> seen;
  for (const fs::path& candidate : candidates) {
    const fs::path dir = candidate.lexically_normal();
    if (std::find(seen.begin(), seen.end(), dir) != seen.end()) continue;  // "/.." is "/"
    if (HasIndex(dir)) return dir;
    seen.push_back(dir);
    tried += (tried.empty() ? "" : ", ") + dir.string();
  }
  throw Error("the web viewer is not built (no index.html in " + tried + "); " + kBuildViewer +
              ", or pass --viewer DIR or set EYELEVEL_VIEWER_DIR");
}

std::string ContentTypeFor(const fs::path& file) {
  static const std::pair<const char*, const char*> kTypes[] = {
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".map", "application/json"},
      {".glb", "model/gltf-binary"},
      {".gltf", "model/gltf+json"},
      {".bin", "application/octet-stream"},
      {".png", "image/png"},
      {".jpg", "image/jpeg"},
      {".jpeg", "image/jpeg"},
      {".webp", "image/webp"},
      {".svg", "image/svg+xml"},
      {".ico", "image/x-icon"},
      {".wasm", "application/wasm"},
      {".txt", "text/plain; charset=utf-8"},
  };
  const std::string ext = LowerExtension(file);
  for (const auto& [known, type] : kTypes) {
    if (ext == known) return type;
  }
  return "application/octet-stream";
}

std::string SceneIndexJson(const fs::path& scenes_dir) {
  struct Scene {
    std::string relative;  // path below the scenes folder, '/'-separated
    std::string name;
  };
  std::vector<Scene> scenes;
  std::error_code ec;
  const fs::path root = fs::weakly_canonical(scenes_dir, ec);
  fs::recursive_directory_iterator it(root, fs::directory_options::skip_permission_denied, ec);
  for (; !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const fs::directory_entry& entry = *it;
    std::error_code entry_ec;
    if (entry.is_directory(entry_ec)) {
      if (it.depth() + 1 >= kMaxManifestDepth) it.disable_recursion_pending();
      continue;
    }
    if (LowerExtension(entry.path()) != ".json" || !entry.is_regular_file(entry_ec)) continue;
    const std::string relative = entry.path().lexically_relative(root).generic_string();
    // Read only what the server would serve, and nothing it shadows.
    const std::optional<fs::path> real = ResolveWithin(root, entry.path());
    if (!real) {
      spdlog::debug("scene index: {} resolves outside {}, skipped", relative, root.string());
      continue;
    }
    if (relative == "index.json") {
      spdlog::debug("scene index: {} is shadowed by the generated listing, skipped", relative);
      continue;
    }
    if (fs::file_size(*real, entry_ec) > kMaxManifestBytes || entry_ec) {
      spdlog::debug("scene index: {} is too large for a manifest, skipped", relative);
      continue;
    }
    std::ifstream in(*real, std::ios::binary);
    const nlohmann::json manifest = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
    if (manifest.is_discarded()) {
      spdlog::debug("scene index: {} is unreadable or not valid JSON, skipped", relative);
      continue;
    }
    const auto format = manifest.is_object() ? manifest.find("format") : manifest.end();
    if (!manifest.is_object() || format == manifest.end() || *format != "eyelevel-scene") {
      continue;
    }
    const auto name = manifest.find("name");
    std::string shown = name != manifest.end() && name->is_string()
                            ? CleanSceneName(name->get<std::string>())
                            : std::string();
    if (shown.empty()) shown = CleanSceneName(entry.path().stem().string());
    scenes.push_back({relative, shown.empty() ? "scene" : shown});
  }
  if (ec) spdlog::debug("scene index: listing {} stopped: {}", root.string(), ec.message());
  std::sort(scenes.begin(), scenes.end(),
            [](const Scene& a, const Scene& b) { return a.relative < b.relative; });
  nlohmann::json list = nlohmann::json::array();
  for (const Scene& scene : scenes) {
    list.push_back(
        {{"name", scene.name}, {"manifest", "/scenes/" + EncodeUrlPath(scene.relative)}});
  }
  // Names are valid UTF-8 by now; paths are %-encoded. `replace` only guards the listing.
  return HtmlSafeJson(nlohmann::json{{"scenes", list}}.dump(
             -1, ' ', false, nlohmann::json::error_handler_t::replace)) +
         "\n";
}

namespace {

// Connections -------------------------------------------------------------------------------------
// One front thread owns every connection that is waiting for its request head (or lingering
// after its last response): it reads them all with poll() and enforces the head deadline, so a
// slow client costs a buffer, never a thread. A complete head goes to the worker pool, which
// answers it through httplib and hands the connection back (keep-alive) or closes it.

// One client connection. Owned by exactly one thread at a time (the front thread or a worker).
struct Connection {
  int fd = -1;
  std::string remote_ip;
  int remote_port = 0;
  std::string local_ip;
  int local_port = 0;
  std::string buffer;   // bytes received and not yet consumed by a request
  size_t scanned = 0;   // buffer[0, scanned) was searched for the end of the head
  size_t head_end = 0;  // one past the blank line that ends the head, once it has arrived
  // While waiting: the time the head must be complete by; while lingering: the time to close.
  Clock::time_point deadline;
  bool lingering = false;      // answered and write side shut down: input is only drained
  int requests = 0;            // requests answered on it so far
  uint64_t waiting_since = 0;  // when it began to wait, in the front thread's count of arrivals
};

// Looks for the blank line that ends the request head in c.buffer, resuming where the last look
// stopped, and sets c.head_end past it. httplib reads the head line by line up to the same
// "\r\n\r\n", so once this is found it never waits for the client.
bool FindHeadEnd(Connection& c) {
  if (c.head_end != 0) return true;
  const size_t at = c.buffer.find("\r\n\r\n", c.scanned < 3 ? 0 : c.scanned - 3);
  c.scanned = c.buffer.size();
  if (at == std::string::npos) return false;
  c.head_end = at + 4;
  return true;
}

// Removes the Range header lines longer than kMaxRangeHeaderBytes from the head
// buffer[0, head_end) and returns the head's new end.
size_t DropOverlongRangeHeaders(std::string& buffer, size_t head_end) {
  static constexpr std::string_view kRange = "range:";
  for (size_t begin = buffer.find('\n') + 1; begin < head_end;) {  // after the request line
    const size_t length = buffer.find('\n', begin) + 1 - begin;    // the head ends in "\n"
    bool range = length > kMaxRangeHeaderBytes;
    for (size_t k = 0; range && k < kRange.size(); ++k) {
      range = std::tolower(static_cast<unsigned char>(buffer[begin + k])) == kRange[k];
    }
    if (range) {
      buffer.erase(begin, length);
      head_end -= length;
    } else {
      begin += length;
    }
  }
  return head_end;
}

// Waits up to `timeout_ms` for `events` on `fd`; true when they (or an error the next call
// reports) occurred.
bool WaitFor(int fd, short events, int timeout_ms) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    pollfd entry{fd, events, 0};
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
    const int ready = poll(&entry, 1, static_cast<int>(std::max<int64_t>(0, left.count())));
    if (ready > 0) return true;
    if (ready == 0 || errno != EINTR) return false;
  }
}

// Sends `bytes` without waiting (best effort: a fresh socket's buffer holds a short response).
void SendNow(int fd, const std::string& bytes) {
  [[maybe_unused]] const ssize_t sent =
      send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
}

// A complete response refusing a request with `status`, for the front thread to send.
std::string Refusal(int status) {
  const std::string body = ErrorBody(status);
  return "HTTP/1.1 " + std::to_string(status) + " " + StatusReason(status) +
         "\r\nContent-Type: text/plain; charset=utf-8\r\nContent-Length: " +
         std::to_string(body.size()) + "\r\nCache-Control: no-cache\r\nConnection: close\r\n\r\n" +
         body;
}

// Numeric host and port of a socket address.
void AddressParts(const sockaddr_storage& address, socklen_t size, std::string& ip, int& port) {
  char host[NI_MAXHOST] = "";
  char service[NI_MAXSERV] = "";
  if (getnameinfo(reinterpret_cast<const sockaddr*>(&address), size, host, sizeof(host), service,
                  sizeof(service), NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
    ip = host;
    port = std::atoi(service);
  }
}

// The httplib::Stream of a connection being answered: the bytes the front thread buffered, then
// the socket, every wait for the client bounded by the I/O timeout. Used by one thread.
class ConnectionStream final : public httplib::Stream {
 public:
  ConnectionStream(const Connection& connection, int timeout_ms)
      : c_(connection), timeout_ms_(timeout_ms) {}

  // Bytes of the connection's buffer read so far.
  size_t consumed() const { return consumed_; }

  bool is_readable() const override {
    return consumed_ < c_.buffer.size() || WaitFor(c_.fd, POLLIN, timeout_ms_);
  }
  bool is_writable() const override { return WaitFor(c_.fd, POLLOUT, timeout_ms_); }

  ssize_t read(char* ptr, size_t size) override {
    if (consumed_ < c_.buffer.size()) {
      const size_t n = std::min(size, c_.buffer.size() - consumed_);
      std::memcpy(ptr, c_.buffer.data() + consumed_, n);
      consumed_ += n;
      return static_cast<ssize_t>(n);
    }
    for (;;) {
      const ssize_t n = recv(c_.fd, ptr, size, 0);
      if (n >= 0) return n;
      if (errno == EINTR) continue;
      if ((errno != EAGAIN && errno != EWOULDBLOCK) || !WaitFor(c_.fd, POLLIN, timeout_ms_)) {
        return -1;
      }
    }
  }

  using httplib::Stream::write;
  ssize_t write(const char* ptr, size_t size) override {
    for (;;) {
      const ssize_t n = send(c_.fd, ptr, size, MSG_NOSIGNAL);
      if (n >= 0) return n;
      if (errno == EINTR) continue;
      if ((errno != EAGAIN && errno != EWOULDBLOCK) || !WaitFor(c_.fd, POLLOUT, timeout_ms_)) {
        return -1;
      }
    }
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = c_.remote_ip;
    port = c_.remote_port;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = c_.local_ip;
    port = c_.local_port;
  }
  socket_t socket() const override { return c_.fd; }

 private:
  const Connection& c_;
  int timeout_ms_;
  size_t consumed_ = 0;
};

// httplib's request parser and response writer (with the handlers installed on it), run on the
// connections this file accepts: httplib::Server's own listener and thread pool are never used.
class RequestProcessor final : public httplib::Server {
 public:
  // Reads one request from `stream`, answers it and returns false when the connection failed;
  // sets `connection_closed` when it must not carry another request. `last` asks the client to
  // close; `setup` sees the parsed request before it is answered. Thread-safe.
  bool Answer(httplib::Stream& stream, bool last, bool& connection_closed,
              const std::function<void(httplib::Request&)>& setup) {
    return process_request(stream, last, connection_closed, setup);
  }

  // httplib streams response bodies only while its listening socket is set (it clears it to shut
  // down); this server owns the socket and sets it here: the listener while serving,
  // INVALID_SOCKET to cut off every response at its next chunk.
  void SetListener(socket_t sock) { svr_sock_ = sock; }
};

// A non-blocking socket listening on host:port, or an Error naming them and the reason.
int Listen(const std::string& host, int port) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(port);
  int error = EADDRNOTAVAIL;
  const int resolved = getaddrinfo(host.c_str(), service.c_str(), &hints, &found);
  for (const addrinfo* a = resolved == 0 ? found : nullptr; a != nullptr; a = a->ai_next) {
    const int fd =
        socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      error = errno;
      continue;
    }
    // SO_REUSEADDR only allows a quick restart on a port left in TIME_WAIT (SO_REUSEPORT, which
    // would let a second server bind a port in use, stays off).
    const int yes = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    if (bind(fd, a->ai_addr, a->ai_addrlen) == 0 && listen(fd, SOMAXCONN) == 0) {
      freeaddrinfo(found);
      return fd;
    }
    error = errno;
    close(fd);
  }
  if (found != nullptr) freeaddrinfo(found);
  const std::string why = resolved != 0            ? "the address cannot be resolved"
                          : error == EADDRINUSE    ? "the port is already in use"
                          : error == EADDRNOTAVAIL ? "the address is not one of this machine's"
                          : error == EACCES        ? "permission denied"
                                                   : "the address cannot be bound";
  throw Error("cannot listen on " + HostPort(host, port) + ": " + why +
              " (choose another --port or --host)");
}

// The port socket `fd` is bound to (`fallback` if that cannot be told).
int BoundPort(int fd, int fallback) {
  sockaddr_storage bound{};
  socklen_t size = sizeof(bound);
  std::string ip;
  int port = fallback;
  if (getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &size) == 0) {
    AddressParts(bound, size, ip, port);
  }
  return port;
}

// `requested` connections, lowered so that they fit the process's open-file limit.
int ConnectionLimit(int requested) {
  rlimit files{};
  if (getrlimit(RLIMIT_NOFILE, &files) != 0 || files.rlim_cur == RLIM_INFINITY) return requested;
  const auto room = static_cast<int64_t>(files.rlim_cur) - kReservedFds;
  return static_cast<int>(std::clamp<int64_t>(room, 1, requested));
}

}  // namespace

struct StaticServer::Impl {
  // What the front thread does next with a connection it reads.
  enum class Next { kWait, kAnswer, kClose };
  // What a worker does with a connection after answering a request on it.
  enum class After { kKeepAlive, kLinger, kClose };

  RequestProcessor processor;
  fs::path scenes_root;  // canonical
  fs::path viewer_root;  // canonical

  // Set by Start(), read-only while serving.
  int listen_fd = -1;
  int wake_fd = -1;  // an eventfd: wakes the front thread (stop, connections handed back)
  int max_connections = 0;
  std::chrono::milliseconds head_timeout{0};
  int io_timeout_ms = 0;
  std::thread front;
  std::vector<std::thread> workers;

  std::atomic<bool> running{false};
  std::atomic<int> open_connections{0};
  uint64_t arrivals = 0;  // connections that began to wait (front thread only)

  std::mutex mutex;                      // guards the members below
  std::condition_variable work_ready;    // `ready` has a connection, or stopping
  std::condition_variable workers_idle;  // `answering` became empty
  bool stopping = false;
  std::deque<std::unique_ptr<Connection>> ready;      // heads complete, waiting for a worker
  std::vector<std::unique_ptr<Connection>> returned;  // answered, for the front thread
  std::set<int> answering;                            // sockets of connections being answered

  // Answers every request (installed as the pre-routing handler, so httplib's own routing and
  // file serving never run). `req` is writable only for its byte ranges, which are cleared: the
  // answer already is the part asked for, and httplib must not apply them again.
  void Handle(httplib::Request& req, httplib::Response& res) const {
    const httplib::Ranges ranges = std::move(req.ranges);
    req.ranges.clear();
    res.set_header("Cache-Control", "no-cache");
    res.set_header("X-Content-Type-Options", "nosniff");
    if (HasBody(req)) res.set_header("Connection", "close");  // the body is never read
    if (req.method != "GET" && req.method != "HEAD") {
      res.set_header("Allow", "GET, HEAD");
      SetError(res, 405);
      return;
    }
    const ParsedTarget target = ParseTarget(req.target);
    const std::vector<std::string>& segments = target.segments;
    const bool scenes = !segments.empty() && segments[0] == "scenes";
    std::optional<fs::path> file;
    if (target.status != 200) {
      SetError(res, target.status);
    } else if (scenes && segments.size() == 2 && segments[1] == "index.json") {
      res.set_content(SceneIndexJson(scenes_root), "application/json");
    } else if (scenes) {
      file = FileUnder(scenes_root, segments, 1);
      if (!file) SetError(res, 404);
    } else {
      file = segments.empty() ? FileUnder(viewer_root, {"index.html"}, 0)
                              : FileUnder(viewer_root, segments, 0);
      if (!file) SetError(res, 404);
    }
    if (file) ServeFile(*file, ranges, res);  // a listing or a refusal is always sent whole
  }

  void Wake() const {
    const uint64_t one = 1;
    [[maybe_unused]] const ssize_t written = write(wake_fd, &one, sizeof(one));
  }

  // Closes the connection's socket. Any thread; a worker's connection only under `mutex` (so
  // Stop() never shuts down a socket number that was reused).
  void Close(Connection& c) {
    close(c.fd);
    c.fd = -1;
    --open_connections;
  }

  // Shuts the connection's write side (what was sent is still delivered, then the end of the
  // stream); from now on its input is drained until the client closes or kLinger has passed.
  static void Linger(Connection& c, Clock::time_point now) {
    shutdown(c.fd, SHUT_WR);
    c.lingering = true;
    c.deadline = now + kLinger;
    c.buffer = std::string();
  }

  // Refuses a request the front thread cannot pass on (408, 414, 431) and lets the connection
  // linger.
  static void Refuse(Connection& c, int status, Clock::time_point now) {
    spdlog::debug("{}:{}: refused, {} {}", c.remote_ip, c.remote_port, status,
                  StatusReason(status));
    SendNow(c.fd, Refusal(status));
    Linger(c, now);
  }

  // Hands a connection whose head is complete to the workers.
  void Enqueue(std::unique_ptr<Connection> c) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      ready.push_back(std::move(c));
    }
    work_ready.notify_one();
  }

  // Reads what the client sent (front thread), at most a few reads' worth per call, so that one
  // fast sender cannot hold the thread.
  Next Receive(Connection& c, Clock::time_point now) {
    bool ended = false;  // end of stream or an error
    char drain[16u << 10];
    for (int reads = 0; reads < 4; ++reads) {
      ssize_t n = 0;
      if (c.lingering) {
        n = recv(c.fd, drain, sizeof(drain), 0);
      } else {
        const size_t old_size = c.buffer.size();
        const size_t room = kMaxHeadBytes - std::min(kMaxHeadBytes, old_size);
        if (room == 0) break;
        c.buffer.resize(old_size + std::min(room, sizeof(drain)));
        n = recv(c.fd, c.buffer.data() + old_size, c.buffer.size() - old_size, 0);
        c.buffer.resize(old_size + static_cast<size_t>(std::max<ssize_t>(n, 0)));
      }
      if (n > 0) continue;
      if (n < 0 && errno == EINTR) continue;
      ended = n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK);
      break;
    }
    if (c.lingering) return ended ? Next::kClose : Next::kWait;
    if (FindHeadEnd(c)) return Next::kAnswer;  // even when the client has half-closed since
    if (ended) return Next::kClose;
    if (c.buffer.size() >= kMaxHeadBytes) {
      Refuse(c, c.buffer.find('\n') == std::string::npos ? 414 : 431, now);
    }
    return Next::kWait;
  }

  // A connection whose deadline has passed (front thread): a partial head is refused (408), an
  // idle keep-alive or lingering connection closed.
  static Next Expire(Connection& c, Clock::time_point now) {
    if (c.lingering || c.buffer.empty()) return Next::kClose;
    Refuse(c, 408, now);
    return Next::kWait;
  }

  // Closes the waiting connection that has waited longest (lingering ones first), to make room.
  bool EvictOldest(std::vector<std::unique_ptr<Connection>>& waiting) {
    if (waiting.empty()) return false;
    const auto oldest =
        std::min_element(waiting.begin(), waiting.end(), [](const auto& a, const auto& b) {
          return std::make_pair(!a->lingering, a->waiting_since) <
                 std::make_pair(!b->lingering, b->waiting_since);
        });
    spdlog::debug("{}:{}: dropped to make room (connection limit {})", (*oldest)->remote_ip,
                  (*oldest)->remote_port, max_connections);
    Close(**oldest);
    std::iter_swap(oldest, waiting.end() - 1);
    waiting.pop_back();
    return true;
  }

  // Accepts the connections waiting on the listener (front thread). Returns when accepting may
  // resume: now, or later after a failure.
  Clock::time_point AcceptNew(std::vector<std::unique_ptr<Connection>>& waiting,
                              Clock::time_point now) {
    for (int i = 0; i < kAcceptBatch; ++i) {
      sockaddr_storage peer{};
      socklen_t peer_size = sizeof(peer);
      const int fd = accept4(listen_fd, reinterpret_cast<sockaddr*>(&peer), &peer_size,
                             SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) {
        const int error = errno;
        if (error == EINTR || error == ECONNABORTED) continue;
        if (error == EAGAIN || error == EWOULDBLOCK) break;
        if ((error == EMFILE || error == ENFILE) && EvictOldest(waiting)) continue;
        spdlog::debug("serve: accept failed ({}); accepting again shortly", std::strerror(error));
        return now + kAcceptPause;
      }
      if (open_connections >= max_connections && !EvictOldest(waiting)) {
        SendNow(fd, Refusal(503));  // every connection is being answered
        close(fd);
        continue;
      }
      ++open_connections;
      auto c = std::make_unique<Connection>();
      c->fd = fd;
      AddressParts(peer, peer_size, c->remote_ip, c->remote_port);
      sockaddr_storage local{};
      socklen_t local_size = sizeof(local);
      if (getsockname(fd, reinterpret_cast<sockaddr*>(&local), &local_size) == 0) {
        AddressParts(local, local_size, c->local_ip, c->local_port);
      }
      c->deadline = now + head_timeout;
      c->waiting_since = ++arrivals;
      waiting.push_back(std::move(c));
    }
    return now;
  }

  // The front thread: accepts connections and reads request heads until Stop().
  void FrontLoop() {
    std::vector<std::unique_ptr<Connection>> waiting;  // connections read by this thread
    std::vector<pollfd> polled;
    Clock::time_point accept_again = Clock::now();
    for (;;) {
      // Take back the connections the workers have answered
      std::vector<std::unique_ptr<Connection>> back;
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (stopping) break;
        back.swap(returned);
      }
      for (auto& c : back) {
        if (!c->lingering && FindHeadEnd(*c)) {
          Enqueue(std::move(c));  // the next request had arrived with the last one
        } else {
          c->waiting_since = ++arrivals;
          waiting.push_back(std::move(c));
        }
      }

      // Wait for bytes, a connection, a deadline or a wake-up
      Clock::time_point now = Clock::now();
      const bool accepting = now >= accept_again;
      Clock::time_point next = accepting ? Clock::time_point::max() : accept_again;
      polled.assign({{wake_fd, POLLIN, 0}, {accepting ? listen_fd : -1, POLLIN, 0}});
      for (const auto& c : waiting) {
        polled.push_back({c->fd, POLLIN, 0});
        next = std::min(next, c->deadline);
      }
      const int timeout_ms =
          next == Clock::time_point::max()
              ? -1
              : static_cast<int>(std::clamp<int64_t>(
                    std::chrono::ceil<std::chrono::milliseconds>(next - now).count(), 0, 60000));
      if (poll(polled.data(), polled.size(), timeout_ms) < 0 && errno != EINTR) {
        spdlog::error("serve: poll failed: {}", std::strerror(errno));
        break;
      }
      if (polled[0].revents != 0) {
        uint64_t wakes = 0;
        [[maybe_unused]] const ssize_t n = read(wake_fd, &wakes, sizeof(wakes));
      }

      // Read what arrived; refuse or drop what is overdue
      now = Clock::now();
      size_t kept = 0;
      for (size_t i = 0; i < waiting.size(); ++i) {
        Connection& c = *waiting[i];
        Next step = polled[i + 2].revents != 0 ? Receive(c, now) : Next::kWait;
        if (step == Next::kWait && now >= c.deadline) step = Expire(c, now);
        if (step == Next::kAnswer) {
          Enqueue(std::move(waiting[i]));
        } else if (step == Next::kClose) {
          Close(c);
        } else if (kept != i) {
          waiting[kept++] = std::move(waiting[i]);
        } else {
          ++kept;
        }
      }
      waiting.resize(kept);
      if ((polled[1].revents & POLLIN) != 0) accept_again = AcceptNew(waiting, now);
    }
    running = false;
    for (auto& c : waiting) Close(*c);
  }

  // Answers the request at the head of c.buffer (worker thread).
  After Answer(Connection& c) {
    c.head_end = DropOverlongRangeHeaders(c.buffer, c.head_end);
    ConnectionStream stream(c, io_timeout_ms);
    const bool last = c.requests + 1 >= kMaxRequestsPerConnection;
    bool closed = false;
    bool has_body = false;
    bool ok = false;
    try {
      ok = processor.Answer(stream, last, closed,
                            [&has_body](httplib::Request& req) { has_body = HasBody(req); });
    } catch (const std::exception& e) {
      spdlog::warn("{}:{}: {}", c.remote_ip, c.remote_port, e.what());
    }
    ++c.requests;
    c.buffer.erase(0, stream.consumed());
    c.scanned = 0;
    c.head_end = 0;
    if (!ok || stream.consumed() == 0) return After::kClose;
    if (closed || last || has_body) return After::kLinger;
    return After::kKeepAlive;
  }

  // A worker thread: answers connections whose head is complete until Stop().
  void WorkerLoop() {
    for (;;) {
      std::unique_ptr<Connection> c;
      {
        std::unique_lock<std::mutex> lock(mutex);
        work_ready.wait(lock, [this] { return stopping || !ready.empty(); });
        if (stopping) return;
        c = std::move(ready.front());
        ready.pop_front();
        answering.insert(c->fd);
      }
      const After after = Answer(*c);
      bool handed_back = false;
      {
        std::lock_guard<std::mutex> lock(mutex);
        answering.erase(c->fd);
        if (stopping || after == After::kClose) {
          Close(*c);
        } else {
          const Clock::time_point now = Clock::now();
          if (after == After::kLinger) {
            Linger(*c, now);
          } else {
            c->deadline = now + head_timeout;  // for the next request's head
          }
          returned.push_back(std::move(c));
          handed_back = true;
        }
        if (answering.empty()) workers_idle.notify_all();
      }
      if (handed_back) Wake();
    }
  }
};

StaticServer::StaticServer(ServeOptions options)
    : options_(std::move(options)), impl_(std::make_unique<Impl>()) {
  options_.Check();
  options_.viewer_dir = FindViewerDir(options_.viewer_dir);
  std::error_code ec;
  impl_->scenes_root = fs::canonical(options_.scenes_dir, ec);
  if (ec) throw Error("scenes folder " + options_.scenes_dir.string() + ": " + ec.message());
  impl_->viewer_root = fs::canonical(options_.viewer_dir, ec);
  if (ec) throw Error("viewer folder " + options_.viewer_dir.string() + ": " + ec.message());

  httplib::Server& server = impl_->processor;
  // Advertised in each response's Keep-Alive header; the front thread enforces them.
  server.set_keep_alive_timeout((options_.head_timeout_ms + 999) / 1000);
  server.set_keep_alive_max_count(kMaxRequestsPerConnection);
  const Impl* impl = impl_.get();
  server.set_pre_routing_handler([impl](const httplib::Request& req, httplib::Response& res) {
    try {
      // The Request is httplib's own non-const object, handed over as const: clearing its ranges
      // is the one way to keep httplib from applying the Range header itself.
      impl->Handle(const_cast<httplib::Request&>(req), res);
    } catch (const std::exception& e) {
      spdlog::warn("{} {}: {}", req.method, Printable(req.target), e.what());
      const_cast<httplib::Request&>(req).ranges.clear();
      res = httplib::Response();
      res.set_header("Cache-Control", "no-cache");
      SetError(res, 500);
    }
    return httplib::Server::HandlerResponse::Handled;
  });
  server.set_logger([](const httplib::Request& req, const httplib::Response& res) {
    spdlog::debug("{} {} {}", req.method, Printable(req.target), res.status);
  });
}

StaticServer::~StaticServer() { Stop(); }

int StaticServer::Start() {
  Impl& s = *impl_;
  EL_CHECK(!s.front.joinable() && s.listen_fd < 0);
  s.listen_fd = Listen(options_.host, options_.port);
  const int bound_port = BoundPort(s.listen_fd, options_.port);
  s.wake_fd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (s.wake_fd < 0) {
    const std::string why = std::strerror(errno);
    close(s.listen_fd);
    s.listen_fd = -1;
    throw Error("cannot serve on " + HostPort(options_.host, bound_port) + ": " + why);
  }
  options_.port = bound_port;
  s.max_connections = ConnectionLimit(options_.max_connections);
  s.head_timeout = std::chrono::milliseconds(options_.head_timeout_ms);
  s.io_timeout_ms = options_.io_timeout_ms;
  s.processor.SetListener(s.listen_fd);
  const int threads =
      options_.threads > 0
          ? options_.threads
          : static_cast<int>(std::max(16u, 2 * std::thread::hardware_concurrency()));
  spdlog::debug("serve: {} threads, at most {} connections, request heads within {} ms", threads,
                s.max_connections, options_.head_timeout_ms);
  s.running = true;
  s.front = std::thread([&s] { s.FrontLoop(); });
  for (int i = 0; i < threads; ++i) s.workers.emplace_back([&s] { s.WorkerLoop(); });
  return bound_port;
}

void StaticServer::Stop() {
  Impl& s = *impl_;
  if (!s.front.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    s.stopping = true;
  }
  s.work_ready.notify_all();
  s.Wake();
  // The front thread closes the connections waiting for a request; then nothing is accepted.
  s.front.join();
  close(s.listen_fd);
  s.listen_fd = -1;
  {
    // Responses in progress get a moment to finish; then their sockets are shut down, which
    // fails their next read or write at once, and httplib stops streaming.
    std::unique_lock<std::mutex> lock(s.mutex);
    s.workers_idle.wait_for(lock, kStopGrace, [&s] { return s.answering.empty(); });
    s.processor.SetListener(INVALID_SOCKET);
    for (const int fd : s.answering) shutdown(fd, SHUT_RDWR);
  }
  for (std::thread& worker : s.workers) worker.join();
  s.workers.clear();
  for (auto& c : s.ready) s.Close(*c);
  s.ready.clear();
  for (auto& c : s.returned) s.Close(*c);
  s.returned.clear();
  close(s.wake_fd);
  s.wake_fd = -1;
}

bool StaticServer::IsRunning() const { return impl_->running; }

int RunServe(const ServeOptions& options) {
  // Ctrl-C and SIGTERM are blocked in every thread (the server's threads inherit this mask) and
  // taken synchronously below, so no signal handler ever interrupts a request.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  sigset_t previous;
  pthread_sigmask(SIG_BLOCK, &stop_signals, &previous);
  struct RestoreMask {
    const sigset_t& mask;
    ~RestoreMask() { pthread_sigmask(SIG_SETMASK, &mask, nullptr); }
  } restore{previous};

  StaticServer server(options);
  const int port = server.Start();
  spdlog::info("serving http://{}/ (scenes from {}, viewer from {}); Ctrl-C stops",
               HostPort(options.host, port), server.options().scenes_dir.string(),
               server.options().viewer_dir.string());
  const timespec tick{0, 200'000'000};
  while (server.IsRunning()) {
    const int signal = sigtimedwait(&stop_signals, nullptr, &tick);
    if (signal == SIGINT || signal == SIGTERM) {
      spdlog::info("{}: stopping the server", signal == SIGINT ? "interrupted" : "terminated");
      server.Stop();
      return 0;
    }
  }
  throw Error("the server on " + HostPort(options.host, port) + " stopped unexpectedly");
}

}  // namespace eyelevel
