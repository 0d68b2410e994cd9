// Fuzzes `eyelevel serve` (serve/static_server.h) end to end: the bytes are what one client sends
// on a connection (request lines, headers, paths with percent escapes, Range headers, pipelined
// requests, garbage). One server runs in the process on 127.0.0.1 for the whole session, over a
// scratch scenes folder (a manifest, a .glb, a file outside the folder to try to reach) and a
// viewer folder; each input opens a connection, sends its bytes, half-closes and reads the answer
// until the server closes. A finding is a crash or sanitizer report in the server, a response to
// a path outside the two folders (the secret's bytes), or a server that stops answering.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>

#include "fuzz_util.h"

#include "eyelevel/serve/static_server.h"

namespace {

constexpr const char* kSecret = "EYELEVEL-FUZZ-SECRET-9f2c";

std::unique_ptr<eyelevel::StaticServer>& Server() {
  static std::unique_ptr<eyelevel::StaticServer> server;
  return server;
}

int& Port() {
  static int port = 0;
  return port;
}

// Sends `data` on a fresh connection, half-closes it and returns what came back (at most 4 MB,
// at most 5 s).
std::string Exchange(const uint8_t* data, size_t size) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) std::abort();
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(Port()));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  // Closing with a reset keeps the client's ports out of TIME_WAIT: a session opens hundreds of
  // thousands of connections, more than the ephemeral port range.
  const linger reset{1, 0};
  setsockopt(fd, SOL_SOCKET, SO_LINGER, &reset, sizeof(reset));
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0) {
    std::fprintf(stderr, "fuzz: the server stopped accepting connections (%s)\n",
                 std::strerror(errno));
    std::abort();
  }
  size_t sent = 0;
  while (sent < size) {
    const ssize_t n = send(fd, data + sent, size - sent, MSG_NOSIGNAL);
    if (n <= 0) break;  // The server may close early (a refused head): not a finding.
    sent += static_cast<size_t>(n);
  }
  shutdown(fd, SHUT_WR);
  std::string answer;
  char buffer[65536];
  for (int waited_ms = 0; waited_ms < 5000 && answer.size() < (4u << 20);) {
    pollfd p{fd, POLLIN, 0};
    const int ready = poll(&p, 1, 100);
    if (ready == 0) {
      waited_ms += 100;
      continue;
    }
    const ssize_t n = recv(fd, buffer, sizeof(buffer), 0);
    if (n <= 0) break;
    answer.append(buffer, static_cast<size_t>(n));
  }
  close(fd);
  return answer;
}

void Write(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  using namespace eyelevel;
  fuzz::InitialiseTarget();
  const std::filesystem::path root = fuzz::ScratchDir("http");
  std::filesystem::create_directories(root / "scenes" / "sub");
  std::filesystem::create_directories(root / "viewer");
  Write(root / "secret.txt", kSecret);
  Write(root / "scenes" / "room.json",
        R"({"format": "eyelevel-scene", "name": "<b>room</b>", "glb": "room.glb"})");
  Write(root / "scenes" / "room.glb", std::string(3000, 'g'));
  Write(root / "scenes" / "sub" / "a.json", R"({"format": "eyelevel-scene"})");
  Write(root / "viewer" / "index.html", "<html>viewer</html>");
  std::error_code ec;
  std::filesystem::create_symlink(root / "secret.txt", root / "scenes" / "link.txt", ec);
  ServeOptions options;
  options.scenes_dir = root / "scenes";
  options.viewer_dir = root / "viewer";
  options.port = 0;
  options.head_timeout_ms = 500;
  options.io_timeout_ms = 500;
  options.threads = 2;
  Server() = std::make_unique<StaticServer>(options);
  Port() = Server()->Start();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string answer = Exchange(data, size);
  if (answer.find(kSecret) != std::string::npos) {
    std::fprintf(stderr, "fuzz: the server sent a file from outside its folders\n");
    std::abort();
  }
  return 0;
}
