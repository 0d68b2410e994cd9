// `eyelevel serve`: a static HTTP server for the web/VR viewer and the scenes exported for it.
// URL layout: /scenes/index.json is a listing of the scene manifests, generated on each request;
// /scenes/<path> are the files of the scenes folder; every other path is a file of the built viewer
// (/ is its index.html). Only GET and HEAD are answered, nothing outside the two folders is ever
// served, and every response carries `Cache-Control: no-cache` (scenes are re-exported while the
// viewer is open).
//
// Slow or hostile clients cannot take the server: one thread collects every connection's request
// head with poll() under a total deadline, and only complete heads reach the threads that answer
// (cpp-httplib parses them and writes the responses); connections are bounded, the oldest idle
// one giving way to a new one; Range requests are capped and merged; Stop() returns within about
// a second whatever the clients do.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

namespace eyelevel {

// What `eyelevel serve` serves and where it listens.
struct ServeOptions {
  // Folder of exported scenes (manifests, .glb files), served under /scenes/.
  std::filesystem::path scenes_dir;
  // Folder of the built viewer (web/dist, with index.html), served at /. Empty: found by
  // FindViewerDir.
  std::filesystem::path viewer_dir;
  // Address to listen on. The default accepts connections from this machine only; "0.0.0.0"
  // opens the server to the network (e.g. for a standalone headset).
  std::string host = "127.0.0.1";
  // TCP port to listen on, 0-65535; 0 picks a free port (StaticServer::Start returns it).
  int port = 8080;

  // Limits against slow or hostile clients; the defaults suit a viewer on a local network.
  // Time a connection has to deliver a complete request head (request line and headers), ms,
  // counted from its accept or from the end of the previous response on it (keep-alive). A client
  // still sending then is answered 408 and dropped, however steadily it trickles bytes.
  int head_timeout_ms = 5000;
  // Longest wait for the client in one read or write while a request is answered, ms: a client
  // that stops reading its response is dropped after this long.
  int io_timeout_ms = 5000;
  // Most connections open at once (lowered to what the process's open-file limit allows). At the
  // limit a new connection takes the place of the one that has waited longest for its request
  // head, so idle or slow clients never lock others out; only when every connection is being
  // answered is a new one refused (503).
  int max_connections = 512;
  // Threads that answer requests whose head has arrived; 0 picks max(16, 2 x cores). Slow
  // clients never hold one while they send their head.
  int threads = 0;

  // Throws Error (one line naming the folder or option) unless scenes_dir is an existing folder,
  // viewer_dir is empty or a folder with index.html, host is set, port is in 0-65535, the
  // timeouts and max_connections are positive and threads is not negative.
  void Check() const;
};

// The viewer folder to serve: `explicit_dir` when given (an Error if it has no index.html), else
// $EYELEVEL_VIEWER_DIR when set (likewise), else the first of <exe>/../web/dist,
// <exe>/../../web/dist, <exe>/../../../web/dist and the source tree's web/dist that has an
// index.html. Throws Error saying the viewer is not built, the places tried and how to build it.
std::filesystem::path FindViewerDir(const std::filesystem::path& explicit_dir);

// The Content-Type served for `file`, by its extension (case-insensitive): text/html, model/
// gltf-binary for .glb, ...; application/octet-stream for unknown extensions.
std::string ContentTypeFor(const std::filesystem::path& file);

// The body of /scenes/index.json for `scenes_dir`: {"scenes":[{"name":..,"manifest":..},..]} with
// one entry per scene manifest, sorted by path. A manifest is a *.json file at most three folder
// levels deep (`room.json` .. `a/b/c/room.json`) whose top-level object has "format":
// "eyelevel-scene" and that resolves inside `scenes_dir`; "name" is its "name" field, else the file
// stem; "manifest" is its URL (/scenes/<percent-encoded relative path>). Unreadable or invalid
// files are skipped (debug log). Names are cleaned for display: invalid UTF-8 becomes U+FFFD,
// control and bidirectional-override characters are dropped (line breaks and tabs become spaces),
// runs of spaces collapse, and at most 120 characters are kept; a name left empty falls back to
// the (cleaned) stem, then to "scene". '<', '>' and '&' are written as \u escapes, so the listing
// stays inert even where it is mistaken for HTML. Thread-safe.
std::string SceneIndexJson(const std::filesystem::path& scenes_dir);

// An HTTP server of ServeOptions running on background threads: one accepts connections and
// collects request heads (ServeOptions' limits), a pool answers complete requests concurrently
// with cpp-httplib's parser and response writer. Connections are kept alive for further requests
// (up to 100 each). A Range request gets at most 16 ranges, clamped to the file, sorted and merged
// where they overlap or touch (more: the whole file, 200), so no response is larger than the file
// plus the multipart framing; Range headers over 512 bytes are ignored. Each request is logged at
// debug level (method, path, status). Start() and Stop() are for one thread at a time.
class StaticServer {
 public:
  // Resolves the viewer folder (FindViewerDir(options.viewer_dir)) and checks the options; throws
  // Error when they are unusable. Does not listen yet.
  explicit StaticServer(ServeOptions options);
  // Stops the server (Stop()).
  ~StaticServer();
  StaticServer(const StaticServer&) = delete;
  StaticServer& operator=(const StaticServer&) = delete;

  // Binds host:port, starts answering requests on a background thread and returns the bound
  // port (the chosen one when options.port is 0). Throws Error naming host:port when the address
  // cannot be bound (port in use, address not on this machine). Call once.
  int Start();

  // Stops listening, closes every connection waiting for a request, gives the responses in
  // progress up to one second to finish, then cuts off the rest and joins the background threads:
  // returns within about a second whatever the clients do. Idempotent; safe to call when Start()
  // was never called.
  void Stop();

  // True between a successful Start() and Stop() while the listener is up.
  bool IsRunning() const;

  // The options in effect (viewer_dir resolved; port the bound one after Start()).
  const ServeOptions& options() const { return options_; }

 private:
  struct Impl;
  ServeOptions options_;
  std::unique_ptr<Impl> impl_;
};

// Serves `options` until SIGINT or SIGTERM: logs `serving http://HOST:PORT/ (scenes from DIR,
// viewer from V); Ctrl-C stops`, blocks, then stops the server (StaticServer::Stop, within about
// a second of the signal) and returns 0. Throws Error like StaticServer. For the command line;
// tests use StaticServer.
int RunServe(const ServeOptions& options);

}  // namespace eyelevel
