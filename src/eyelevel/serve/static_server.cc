#include "eyelevel/serve/static_server.h"

#include <errno.h>
#include <httplib.h>
#include <pthread.h>
#include <signal.h>
#include <sys/socket.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <optional>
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

void SetError(httplib::Response& res, int status) {
  const char* reason = status == 400   ? "bad request"
                       : status == 404 ? "not found"
                       : status == 405 ? "method not allowed"
                       : status == 416 ? "range not satisfiable"
                                       : "internal server error";
  res.status = status;
  res.set_content(std::to_string(status) + " " + reason + "\n", "text/plain; charset=utf-8");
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

// Keeps the byte ranges of a Range request that overlap a file of `size` bytes, clamped to it
// (httplib 0.11.4 streams them as asked, past the end too). False when none is left (416).
bool ClampRanges(httplib::Ranges& ranges, uintmax_t size) {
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
  ranges = std::move(kept);
  return !ranges.empty();
}

// Answers with the file's bytes, streamed, or the byte ranges `ranges` asks for.
void ServeFile(const fs::path& file, httplib::Ranges& ranges, httplib::Response& res) {
  std::error_code ec;
  const uintmax_t size = fs::file_size(file, ec);
  auto chunks = std::make_shared<FileChunks>(file, size);
  if (ec || !chunks->is_open()) {
    spdlog::debug("cannot open {}", file.string());
    ranges.clear();
    SetError(res, 404);
    return;
  }
  if (!ranges.empty() && !ClampRanges(ranges, size)) {
    SetError(res, 416);
    res.set_header("Content-Range", "bytes */" + std::to_string(size));
    return;
  }
  const std::string type = ContentTypeFor(file);
  if (size == 0) {
    res.set_content("", type);
    return;
  }
  res.set_content_provider(static_cast<size_t>(size), type,
                           [chunks](size_t offset, size_t length, httplib::DataSink& sink) {
                             return chunks->Send(offset, length, sink);
                           });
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
    scenes.push_back({relative, name != manifest.end() && name->is_string()
                                    ? name->get<std::string>()
                                    : entry.path().stem().string()});
  }
  if (ec) spdlog::debug("scene index: listing {} stopped: {}", root.string(), ec.message());
  std::sort(scenes.begin(), scenes.end(),
            [](const Scene& a, const Scene& b) { return a.relative < b.relative; });
  nlohmann::json list = nlohmann::json::array();
  for (const Scene& scene : scenes) {
    list.push_back(
        {{"name", scene.name}, {"manifest", "/scenes/" + EncodeUrlPath(scene.relative)}});
  }
  // Names come from files: never fail the listing over invalid UTF-8 in one of them.
  return nlohmann::json{{"scenes", list}}.dump(-1, ' ', false,
                                               nlohmann::json::error_handler_t::replace) +
         "\n";
}

struct StaticServer::Impl {
  httplib::Server server;
  std::thread thread;
  std::atomic<bool> listener_done{false};
  fs::path scenes_root;  // canonical
  fs::path viewer_root;  // canonical

  // Answers every request (installed as the pre-routing handler, so httplib's own routing and
  // file serving never run). `req` is writable only for its byte ranges, which httplib applies to
  // the response afterwards: they are clamped to the file, or cleared for other responses.
  void Handle(httplib::Request& req, httplib::Response& res) const {
    res.set_header("Cache-Control", "no-cache");
    res.set_header("X-Content-Type-Options", "nosniff");
    if (req.method != "GET" && req.method != "HEAD") {
      req.ranges.clear();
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
    if (file) {
      ServeFile(*file, req.ranges, res);
    } else {
      req.ranges.clear();  // a listing or a refusal is always sent whole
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

  httplib::Server& server = impl_->server;
  // httplib's default sets SO_REUSEPORT, which lets a second server bind a port already in use;
  // SO_REUSEADDR alone only allows a quick restart on a port left in TIME_WAIT.
  server.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  // An idle keep-alive connection holds Stop() (Ctrl-C) up to this long; reconnecting to a local
  // server costs next to nothing.
  server.set_keep_alive_timeout(1);
  const Impl* impl = impl_.get();
  server.set_pre_routing_handler([impl](const httplib::Request& req, httplib::Response& res) {
    try {
      // The Request is httplib's own non-const object, handed over as const: changing its ranges
      // is the one way to keep httplib from applying a Range header to a refusal.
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
  EL_CHECK(!impl_->thread.joinable());
  httplib::Server& server = impl_->server;
  errno = 0;
  int port = options_.port;
  if (port == 0) {
    port = server.bind_to_any_port(options_.host);
  } else if (!server.bind_to_port(options_.host, port)) {
    port = -1;
  }
  if (port < 0) {
    const int error = errno;
    const std::string why = error == EADDRINUSE      ? "the port is already in use"
                            : error == EADDRNOTAVAIL ? "the address is not one of this machine's"
                            : error == EACCES        ? "permission denied"
                                                     : "the address cannot be bound";
    throw Error("cannot listen on " + HostPort(options_.host, options_.port) + ": " + why +
                " (choose another --port or --host)");
  }
  options_.port = port;
  impl_->thread = std::thread([impl = impl_.get()] {
    impl->server.listen_after_bind();
    impl->listener_done = true;
  });
  // Stop() only reaches a listener that is running: wait for it to start.
  while (!server.is_running() && !impl_->listener_done) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return port;
}

void StaticServer::Stop() {
  if (!impl_->thread.joinable()) return;
  impl_->server.stop();
  impl_->thread.join();
}

bool StaticServer::IsRunning() const { return impl_->server.is_running(); }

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
