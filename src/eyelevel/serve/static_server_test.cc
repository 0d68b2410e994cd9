#include "eyelevel/serve/static_server.h"

#include <arpa/inet.h>
#include <errno.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

namespace fs = std::filesystem;

// What must never come back from any refused request.
const std::string kSecret = "TOP-SECRET-4f1d9c";
const std::string kIndexHtml = "<!doctype html><title>EyeLevel viewer</title>\n";

void WriteFile(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

// Binary GLB-like bytes: every byte value, NULs included.
std::string GlbBytes(size_t size) {
  std::string bytes = "glTF";
  for (size_t i = bytes.size(); i < size; ++i) bytes += static_cast<char>((i * 7 + i / 251) & 255);
  return bytes;
}

// Sends `request` verbatim to address:port (no client-side normalisation of the target) and
// returns the whole response; "" when the connection is refused.
std::string RawExchange(const std::string& address, int port, const std::string& request) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return "";
  timeval timeout{5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  inet_pton(AF_INET, address.c_str(), &addr.sin_addr);
  if (connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    close(fd);
    return "";
  }
  for (size_t sent = 0; sent < request.size();) {
    const ssize_t n = send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<size_t>(n);
  }
  std::string response;
  char buffer[4096];
  for (ssize_t n; (n = recv(fd, buffer, sizeof(buffer), 0)) > 0;) {
    response.append(buffer, static_cast<size_t>(n));
  }
  close(fd);
  return response;
}

std::string RawGet(int port, const std::string& target, const std::string& method = "GET") {
  return RawExchange(
      "127.0.0.1", port,
      method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
}

// The status code of a raw HTTP response, -1 when there is none.
int StatusOf(const std::string& response) {
  if (response.rfind("HTTP/1.", 0) != 0 || response.size() < 12) return -1;
  return std::stoi(response.substr(9, 3));
}

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// A connection to 127.0.0.1:port fed by hand: a slow client, one that stalls, one that never
// reads. Closed when destroyed.
class RawConnection {
 public:
  // Connects; `receive_buffer_bytes` > 0 shrinks the socket's receive buffer first (so a download
  // that is never read stalls the server quickly).
  explicit RawConnection(int port, int receive_buffer_bytes = 0)
      : fd_(socket(AF_INET, SOCK_STREAM, 0)) {
    if (fd_ < 0) return;
    if (receive_buffer_bytes > 0) {
      setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes, sizeof(receive_buffer_bytes));
    }
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
    if (connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
      close(fd_);
      fd_ = -1;
    }
  }
  ~RawConnection() {
    if (fd_ >= 0) close(fd_);
  }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  bool connected() const { return fd_ >= 0; }

  // Sends all of `bytes`; false when the connection is gone.
  bool Send(const std::string& bytes) {
    for (size_t sent = 0; sent < bytes.size();) {
      const ssize_t n = send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return false;
      sent += static_cast<size_t>(n);
    }
    return true;
  }

  // Waits up to `timeout` for the server to close the connection, appending what it sends to
  // `received`; true when it did close (end of stream or reset).
  bool WaitClosed(milliseconds timeout, std::string* received = nullptr) {
    const auto deadline = Clock::now() + timeout;
    for (auto now = Clock::now(); now < deadline; now = Clock::now()) {
      pollfd pfd{fd_, POLLIN, 0};
      const auto left = std::chrono::duration_cast<milliseconds>(deadline - now).count();
      if (poll(&pfd, 1, static_cast<int>(left) + 1) <= 0) continue;
      char buffer[4096];
      const ssize_t n = recv(fd_, buffer, sizeof(buffer), MSG_DONTWAIT);
      if (n > 0 && received != nullptr) received->append(buffer, static_cast<size_t>(n));
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) return true;
    }
    return false;
  }

 private:
  int fd_;
};

// `count` connections that each sent the start of a request head and stopped (slowloris).
std::vector<std::unique_ptr<RawConnection>> OpenSlowClients(int port, int count) {
  std::vector<std::unique_ptr<RawConnection>> clients;
  for (int i = 0; i < count; ++i) {
    auto client = std::make_unique<RawConnection>(port);
    EXPECT_TRUE(client->connected()) << "slow client " << i;
    client->Send("GET /scenes/room.glb HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: " +
                 std::to_string(i) + "\r\n");
    clients.push_back(std::move(client));
  }
  return clients;
}

std::unique_ptr<httplib::Client> MakeClient(int port, const std::string& host = "127.0.0.1") {
  auto client = std::make_unique<httplib::Client>(host, port);
  client->set_url_encode(false);  // send test targets exactly as written
  client->set_connection_timeout(5);
  client->set_read_timeout(5);
  return client;
}

// A scenes folder, a viewer folder and secrets next to them (which no request may reach):
//   T/secret, T/x, T/scenes2/secret     secrets (scenes2 shares the scenes folder's name prefix)
//   T/scenes/room.glb, room.json        a scene
//   T/viewer/index.html, assets/app.js  the viewer
// Blocks SIGTERM on this thread, and so in the threads it starts (they inherit the mask), for its
// lifetime: RunServe's sigtimedwait then takes the signal instead of its default action ending the
// test program.
class BlockSigterm {
 public:
  BlockSigterm() {
    sigset_t term;
    sigemptyset(&term);
    sigaddset(&term, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &term, &previous_);
  }
  ~BlockSigterm() { pthread_sigmask(SIG_SETMASK, &previous_, nullptr); }
  BlockSigterm(const BlockSigterm&) = delete;
  BlockSigterm& operator=(const BlockSigterm&) = delete;

 private:
  sigset_t previous_;
};

class StaticServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteFile(tmp_ / "secret", kSecret);
    WriteFile(tmp_ / "x", kSecret);
    WriteFile(tmp_ / "scenes2" / "secret", kSecret);
    WriteFile(scenes() / "room.glb", glb_);
    WriteFile(scenes() / "room.json", kRoomManifest);
    fs::create_directories(scenes() / "sub");
    WriteFile(viewer() / "index.html", kIndexHtml);
    WriteFile(viewer() / "assets" / "app.js", "console.log('viewer');\n");
  }

  fs::path scenes() const { return tmp_ / "scenes"; }
  fs::path viewer() const { return tmp_ / "viewer"; }

  ServeOptions Options() const {
    ServeOptions options;
    options.scenes_dir = scenes();
    options.viewer_dir = viewer();
    options.port = 0;
    return options;
  }

  // Options() on a port that is free now (a probe server took it and gave it back), for RunServe,
  // which blocks and does not report the port it bound.
  ServeOptions OptionsOnAFreePort() const {
    ServeOptions options = Options();
    StaticServer probe(options);
    options.port = probe.Start();
    return options;
  }

  // Starts a server of `options` (default: Options()) and returns its port.
  int StartServer() { return StartServer(Options()); }
  int StartServer(const ServeOptions& options) {
    server_ = std::make_unique<StaticServer>(options);
    return server_->Start();
  }

  // Expects the response to `target` to be a refusal with status `status` that carries none of
  // the secret's bytes.
  void ExpectRefused(int port, const std::string& target, int status) {
    const std::string response = RawGet(port, target);
    EXPECT_EQ(StatusOf(response), status) << target << "\n" << response;
    EXPECT_EQ(response.find(kSecret), std::string::npos) << target << " leaked the secret";
  }

  static constexpr char kRoomManifest[] =
      R"({"format": "eyelevel-scene", "name": "Living room", "glb": "room.glb"})";
  TempDir tmp_{"eyelevel_serve_test_"};
  const std::string glb_ = GlbBytes(10000);
  std::unique_ptr<StaticServer> server_;
};

TEST_F(StaticServerTest, ServesSceneFilesWithTheirBytesAndContentType) {
  const int port = StartServer();
  auto client = MakeClient(port);
  const httplib::Result glb = client->Get("/scenes/room.glb");
  ASSERT_TRUE(glb) << httplib::to_string(glb.error());
  EXPECT_EQ(glb->status, 200);
  EXPECT_EQ(glb->get_header_value("Content-Type"), "model/gltf-binary");
  EXPECT_EQ(glb->get_header_value("Cache-Control"), "no-cache");
  EXPECT_EQ(glb->body.size(), glb_.size());
  EXPECT_TRUE(glb->body == glb_) << "the GLB's bytes differ";

  const httplib::Result json = client->Get("/scenes/room.json");
  ASSERT_TRUE(json);
  EXPECT_EQ(json->status, 200);
  EXPECT_EQ(json->get_header_value("Content-Type"), "application/json");
  EXPECT_EQ(json->body, kRoomManifest);
}

TEST_F(StaticServerTest, StreamsLargeFilesIntact) {
  const std::string big = GlbBytes((3u << 20) + 12345);  // several streaming chunks
  WriteFile(scenes() / "big.glb", big);
  const int port = StartServer();
  const httplib::Result res = MakeClient(port)->Get("/scenes/big.glb");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->get_header_value("Content-Length"), std::to_string(big.size()));
  EXPECT_EQ(res->body.size(), big.size());
  EXPECT_TRUE(res->body == big) << "the large file's bytes differ";
}

TEST_F(StaticServerTest, AnswersRangeRequestsWithThePart) {
  const int port = StartServer();
  const httplib::Result res = MakeClient(port)->Get("/scenes/room.glb", {{"Range", "bytes=4-11"}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 206);
  EXPECT_EQ(res->body, glb_.substr(4, 8));
  EXPECT_EQ(res->get_header_value("Content-Range"), "bytes 4-11/" + std::to_string(glb_.size()));
}

TEST_F(StaticServerTest, ClampsOrRefusesRangesOutsideTheFile) {
  const int port = StartServer();
  auto client = MakeClient(port);
  const std::string size = std::to_string(glb_.size());
  // A range running past the end is cut at the last byte.
  httplib::Result res = client->Get("/scenes/room.glb", {{"Range", "bytes=9990-20000"}});
  ASSERT_TRUE(res) << httplib::to_string(res.error());
  EXPECT_EQ(res->status, 206);
  EXPECT_EQ(res->body, glb_.substr(9990));
  EXPECT_EQ(res->get_header_value("Content-Range"), "bytes 9990-9999/" + size);
  // The last N bytes.
  res = client->Get("/scenes/room.glb", {{"Range", "bytes=-10"}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 206);
  EXPECT_EQ(res->body, glb_.substr(glb_.size() - 10));
  // A range starting after the end cannot be served.
  res = client->Get("/scenes/room.glb", {{"Range", "bytes=999999-"}});
  ASSERT_TRUE(res) << httplib::to_string(res.error());
  EXPECT_EQ(res->status, 416);
  EXPECT_EQ(res->get_header_value("Content-Range"), "bytes */" + size);
  // Refusals and the listing are sent whole, whatever the Range header says.
  res = client->Get("/scenes/missing.glb", {{"Range", "bytes=3-100"}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 404);
  EXPECT_EQ(res->body, "404 not found\n");
  res = client->Get("/scenes/index.json", {{"Range", "bytes=3-5"}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_NO_THROW(nlohmann::json::parse(res->body)) << res->body;
}

TEST_F(StaticServerTest, ServesTheViewerAtTheRoot) {
  const int port = StartServer();
  auto client = MakeClient(port);
  const httplib::Result index = client->Get("/");
  ASSERT_TRUE(index);
  EXPECT_EQ(index->status, 200);
  EXPECT_EQ(index->body, kIndexHtml);
  EXPECT_EQ(index->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_EQ(index->get_header_value("Cache-Control"), "no-cache");

  const httplib::Result again = client->Get("/index.html?v=2");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 200);
  EXPECT_EQ(again->body, kIndexHtml);

  const httplib::Result js = client->Get("/assets/app.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  EXPECT_EQ(js->body, "console.log('viewer');\n");
  EXPECT_EQ(js->get_header_value("Content-Type"), "text/javascript; charset=utf-8");
}

TEST_F(StaticServerTest, SceneIndexListsExactlyTheValidManifests) {
  WriteFile(scenes() / "sub" / "kitchen.json", R"({"format": "eyelevel-scene"})");
  WriteFile(scenes() / "with space.json", R"({"format": "eyelevel-scene", "name": "Hall"})");
  WriteFile(scenes() / "a" / "b" / "deep.json", R"({"format": "eyelevel-scene", "name": "Deep"})");
  WriteFile(scenes() / "a" / "b" / "c" / "d" / "too_deep.json", R"({"format": "eyelevel-scene"})");
  WriteFile(scenes() / "broken.json", R"({"format": "eyelevel-scene", )");
  WriteFile(scenes() / "other.json", R"({"format": "something-else", "name": "Other"})");
  WriteFile(scenes() / "no_format.json", R"({"name": "No format"})");
  WriteFile(scenes() / "array.json", R"([{"format": "eyelevel-scene"}])");
  WriteFile(scenes() / "notes.txt", R"({"format": "eyelevel-scene"})");
  WriteFile(tmp_ / "outside.json", R"({"format": "eyelevel-scene", "name": "Outside"})");
  fs::create_symlink(tmp_ / "outside.json", scenes() / "outside_link.json");

  const int port = StartServer();
  auto client = MakeClient(port);
  const httplib::Result res = client->Get("/scenes/index.json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/json");
  EXPECT_EQ(res->get_header_value("Cache-Control"), "no-cache");
  const nlohmann::json expected = {
      {"scenes",
       {{{"name", "Deep"}, {"manifest", "/scenes/a/b/deep.json"}},
        {{"name", "Living room"}, {"manifest", "/scenes/room.json"}},
        {{"name", "kitchen"}, {"manifest", "/scenes/sub/kitchen.json"}},
        {{"name", "Hall"}, {"manifest", "/scenes/with%20space.json"}}}}};
  EXPECT_EQ(nlohmann::json::parse(res->body), expected) << res->body;

  // Every listed URL is served.
  const httplib::Result hall = client->Get("/scenes/with%20space.json");
  ASSERT_TRUE(hall);
  EXPECT_EQ(hall->status, 200);
  EXPECT_EQ(nlohmann::json::parse(hall->body)["name"], "Hall");

  // Generated on each request: a new export shows up without a restart.
  WriteFile(scenes() / "zz_new.json", R"({"format": "eyelevel-scene"})");
  const httplib::Result later = client->Get("/scenes/index.json");
  ASSERT_TRUE(later);
  EXPECT_EQ(nlohmann::json::parse(later->body)["scenes"].size(), 5u) << later->body;
}

TEST_F(StaticServerTest, RefusesPathTraversal) {
  const int port = StartServer();
  ExpectRefused(port, "/scenes/../secret", 404);
  ExpectRefused(port, "/scenes/%2e%2e/secret", 404);
  ExpectRefused(port, "/scenes/%2E%2E/secret", 404);
  ExpectRefused(port, "/scenes/.%2e/secret", 404);
  ExpectRefused(port, "/scenes/sub/../../secret", 404);
  ExpectRefused(port, "/scenes//..//secret", 404);
  ExpectRefused(port, "/scenes/..%2fsecret", 400);
  ExpectRefused(port, "/scenes/..%2Fsecret", 400);
  ExpectRefused(port, "/scenes/..%5csecret", 400);
  ExpectRefused(port, "/scenes/..\\secret", 400);
  ExpectRefused(port, "/%2e%2e/x", 404);
  ExpectRefused(port, "/../x", 404);
  ExpectRefused(port, "/assets/../../secret", 404);
  ExpectRefused(port, "/scenes/room.glb%00.txt", 400);
  ExpectRefused(port, "/scenes/%zz", 400);
  ExpectRefused(port, "/scenes/%2", 400);
  ExpectRefused(port, "http://127.0.0.1/scenes/../secret", 400);
  // No double decoding: %252e%252e is the literal name "%2e%2e", which does not exist.
  ExpectRefused(port, "/scenes/%252e%252e/secret", 404);
  // An absolute file path is looked up below the root, never at the file-system root.
  ExpectRefused(port, "//" + (tmp_ / "secret").relative_path().string(), 404);
  ExpectRefused(port, "/scenes/" + (tmp_ / "secret").string(), 404);

  // The same through httplib's client.
  auto client = MakeClient(port);
  for (const std::string target :
       {"/scenes/../secret", "/scenes/%2e%2e/secret", "/scenes/..%2fsecret", "/%2e%2e/x"}) {
    const httplib::Result res = client->Get(target);
    ASSERT_TRUE(res) << target;
    EXPECT_TRUE(res->status == 400 || res->status == 404) << target << ": " << res->status;
    EXPECT_EQ(res->body.find(kSecret), std::string::npos) << target << " leaked the secret";
  }
}

TEST_F(StaticServerTest, RefusesSymlinksThatLeaveTheRoot) {
  fs::create_symlink(tmp_ / "secret", scenes() / "leak.glb");
  fs::create_directory_symlink(tmp_.path(), scenes() / "up");
  // Shares the root's name as a string prefix (T/scenes2 vs T/scenes): still outside.
  fs::create_symlink(tmp_ / "scenes2" / "secret", scenes() / "sibling.glb");
  fs::create_symlink(tmp_ / "secret", viewer() / "leak.js");
  // A link that stays inside the root is served.
  fs::create_symlink(scenes() / "room.glb", scenes() / "sub" / "alias.glb");

  const int port = StartServer();
  ExpectRefused(port, "/scenes/leak.glb", 404);
  ExpectRefused(port, "/scenes/up/secret", 404);
  ExpectRefused(port, "/scenes/up/scenes2/secret", 404);
  ExpectRefused(port, "/scenes/sibling.glb", 404);
  ExpectRefused(port, "/leak.js", 404);

  const httplib::Result alias = MakeClient(port)->Get("/scenes/sub/alias.glb");
  ASSERT_TRUE(alias);
  EXPECT_EQ(alias->status, 200);
  EXPECT_TRUE(alias->body == glb_);
}

TEST_F(StaticServerTest, MissingFilesAndFoldersAre404) {
  const int port = StartServer();
  auto client = MakeClient(port);
  for (const std::string target : {"/scenes/missing.glb", "/scenes/sub", "/scenes/sub/", "/scenes/",
                                   "/scenes", "/assets", "/assets/", "/missing.js"}) {
    const httplib::Result res = client->Get(target);
    ASSERT_TRUE(res) << target;
    EXPECT_EQ(res->status, 404) << target;
    EXPECT_EQ(res->get_header_value("Cache-Control"), "no-cache") << target;
  }
}

TEST_F(StaticServerTest, AnswersOnlyGetAndHead) {
  const int port = StartServer();
  auto client = MakeClient(port);
  const httplib::Result post = client->Post("/", "x=1", "application/x-www-form-urlencoded");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 405);
  EXPECT_EQ(post->get_header_value("Allow"), "GET, HEAD");
  EXPECT_EQ(post->body.find(kIndexHtml), std::string::npos);
  const httplib::Result put = client->Put("/scenes/room.glb", "overwritten", "text/plain");
  ASSERT_TRUE(put);
  EXPECT_EQ(put->status, 405);
  const httplib::Result del = client->Delete("/scenes/room.glb");
  ASSERT_TRUE(del);
  EXPECT_EQ(del->status, 405);
  EXPECT_EQ(StatusOf(RawGet(port, "/", "OPTIONS")), 405);
  EXPECT_TRUE(fs::exists(scenes() / "room.glb"));
}

TEST_F(StaticServerTest, HeadHasContentLengthButNoBody) {
  const int port = StartServer();
  const httplib::Result head = MakeClient(port)->Head("/scenes/room.glb");
  ASSERT_TRUE(head);
  EXPECT_EQ(head->status, 200);
  EXPECT_EQ(head->get_header_value("Content-Length"), std::to_string(glb_.size()));
  EXPECT_EQ(head->get_header_value("Content-Type"), "model/gltf-binary");
  EXPECT_TRUE(head->body.empty());
  // On the wire too: the response ends right after the headers.
  const std::string raw = RawGet(port, "/scenes/room.glb", "HEAD");
  EXPECT_EQ(StatusOf(raw), 200);
  ASSERT_NE(raw.find("\r\n\r\n"), std::string::npos);
  EXPECT_EQ(raw.size(), raw.find("\r\n\r\n") + 4) << raw;
}

TEST_F(StaticServerTest, ListensOnLoopbackOnlyByDefault) {
  EXPECT_EQ(ServeOptions().host, "127.0.0.1");
  EXPECT_EQ(ServeOptions().port, 8080);
  const int port = StartServer();
  EXPECT_EQ(server_->options().host, "127.0.0.1");
  EXPECT_EQ(StatusOf(RawExchange("127.0.0.1", port, "GET / HTTP/1.1\r\nConnection: close\r\n\r\n")),
            200);
  // 127.0.0.2 is this machine too, but not the address the server is bound to.
  EXPECT_EQ(RawExchange("127.0.0.2", port, "GET / HTTP/1.1\r\nConnection: close\r\n\r\n"), "");

  // Control: a server bound to every address does answer there.
  ServeOptions open = Options();
  open.host = "0.0.0.0";
  StaticServer everywhere(open);
  const int open_port = everywhere.Start();
  EXPECT_EQ(
      StatusOf(RawExchange("127.0.0.2", open_port, "GET / HTTP/1.1\r\nConnection: close\r\n\r\n")),
      200);
}

TEST_F(StaticServerTest, MissingScenesFolderIsAnError) {
  ServeOptions options = Options();
  options.scenes_dir = tmp_ / "no_such_scenes";
  std::string message = ErrorMessage([&] { StaticServer server(options); });
  EXPECT_NE(message.find((tmp_ / "no_such_scenes").string()), std::string::npos) << message;
  EXPECT_NE(message.find("not found"), std::string::npos) << message;

  options.scenes_dir = tmp_ / "secret";  // a file
  message = ErrorMessage([&] { options.Check(); });
  EXPECT_NE(message.find((tmp_ / "secret").string()), std::string::npos) << message;
  EXPECT_NE(message.find("not a folder"), std::string::npos) << message;
}

TEST_F(StaticServerTest, ViewerFolderWithoutIndexIsAnError) {
  const fs::path empty = tmp_ / "empty_viewer";
  fs::create_directories(empty);
  std::string message = ErrorMessage([&] { FindViewerDir(empty); });
  EXPECT_NE(message.find(empty.string()), std::string::npos) << message;
  EXPECT_NE(message.find("index.html"), std::string::npos) << message;

  ServeOptions options = Options();
  options.viewer_dir = empty;
  message = ErrorMessage([&] { StaticServer server(options); });
  EXPECT_NE(message.find(empty.string()), std::string::npos) << message;
}

TEST_F(StaticServerTest, FindViewerDirPrefersTheExplicitFolderThenTheEnvironment) {
  const fs::path other = tmp_ / "other_viewer";
  WriteFile(other / "index.html", kIndexHtml);
  const char* saved = std::getenv("EYELEVEL_VIEWER_DIR");
  const std::optional<std::string> previous =
      saved ? std::optional<std::string>(saved) : std::nullopt;

  setenv("EYELEVEL_VIEWER_DIR", other.c_str(), 1);
  EXPECT_EQ(FindViewerDir(viewer()), viewer());
  EXPECT_EQ(FindViewerDir({}), other);
  setenv("EYELEVEL_VIEWER_DIR", (tmp_ / "nowhere").c_str(), 1);
  const std::string message = ErrorMessage([] { FindViewerDir({}); });
  EXPECT_NE(message.find("EYELEVEL_VIEWER_DIR=" + (tmp_ / "nowhere").string()), std::string::npos)
      << message;

  if (previous) {
    setenv("EYELEVEL_VIEWER_DIR", previous->c_str(), 1);
  } else {
    unsetenv("EYELEVEL_VIEWER_DIR");
  }
}

TEST_F(StaticServerTest, PortInUseIsAnErrorNamingThePort) {
  const int port = StartServer();
  ServeOptions options = Options();
  options.port = port;
  StaticServer second(options);
  const std::string message = ErrorMessage([&] { second.Start(); });
  EXPECT_NE(message.find("127.0.0.1:" + std::to_string(port)), std::string::npos) << message;
  EXPECT_NE(message.find("in use"), std::string::npos) << message;
  // The first server still answers, and the port is free again once it stops.
  EXPECT_EQ(StatusOf(RawGet(port, "/")), 200);
  server_->Stop();
  EXPECT_FALSE(server_->IsRunning());
  StaticServer third(options);
  EXPECT_EQ(third.Start(), port);
}

TEST_F(StaticServerTest, RejectsPortsOutOfRange) {
  ServeOptions options = Options();
  options.port = 70000;
  const std::string message = ErrorMessage([&] { options.Check(); });
  EXPECT_NE(message.find("70000"), std::string::npos) << message;
}

TEST_F(StaticServerTest, StopIsIdempotent) {
  StaticServer never_started(Options());
  never_started.Stop();
  StartServer();
  EXPECT_TRUE(server_->IsRunning());
  server_->Stop();
  server_->Stop();
  EXPECT_FALSE(server_->IsRunning());
}

TEST_F(StaticServerTest, RunServeServesUntilSigterm) {
  // Serve on a free port from RunServe (which blocks) on this thread.
  const ServeOptions options = OptionsOnAFreePort();
  const BlockSigterm block;
  std::atomic<int> status{-1};
  std::thread helper([&] {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (status != 200 && std::chrono::steady_clock::now() < deadline) {
      status = StatusOf(RawGet(options.port, "/"));
      if (status != 200) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    kill(getpid(), SIGTERM);
  });
  const int rc = RunServe(options);
  helper.join();
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(status, 200);
  EXPECT_EQ(RawGet(options.port, "/"), "") << "still listening after SIGTERM";
}

TEST_F(StaticServerTest, MergesOverlappingAndOutOfOrderRanges) {
  const int port = StartServer();
  auto client = MakeClient(port);
  const std::string size = std::to_string(glb_.size());
  // Out of order and touching: one part.
  httplib::Result res = client->Get("/scenes/room.glb", {{"Range", "bytes=500-999,0-499"}});
  ASSERT_TRUE(res) << httplib::to_string(res.error());
  EXPECT_EQ(res->status, 206);
  EXPECT_EQ(res->get_header_value("Content-Range"), "bytes 0-999/" + size);
  EXPECT_TRUE(res->body == glb_.substr(0, 1000));
  // Overlapping, one of them the last N bytes: one part.
  res = client->Get("/scenes/room.glb", {{"Range", "bytes=9000-9899,-1500"}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 206);
  EXPECT_EQ(res->get_header_value("Content-Range"), "bytes 8500-9999/" + size);
  EXPECT_TRUE(res->body == glb_.substr(8500));
  // Disjoint ranges stay a multipart response of exactly their parts, in file order.
  res = client->Get("/scenes/room.glb", {{"Range", "bytes=100-109,0-9"}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 206);
  EXPECT_EQ(res->get_header_value("Content-Type").rfind("multipart/byteranges", 0), 0u);
  const size_t first = res->body.find("Content-Range: bytes 0-9/" + size);
  const size_t second = res->body.find("Content-Range: bytes 100-109/" + size);
  ASSERT_NE(first, std::string::npos) << res->body;
  ASSERT_NE(second, std::string::npos) << res->body;
  EXPECT_LT(first, second);
  EXPECT_NE(res->body.find("\r\n\r\n" + glb_.substr(0, 10) + "\r\n", first), std::string::npos);
  EXPECT_NE(res->body.find("\r\n\r\n" + glb_.substr(100, 10) + "\r\n", second), std::string::npos);
  EXPECT_EQ(res->get_header_value("Content-Length"), std::to_string(res->body.size()));
  EXPECT_LT(res->body.size(), 20u + 400u);
}

TEST_F(StaticServerTest, ManyOverlappingRangesNeverOutgrowTheFile) {
  const std::string big = GlbBytes(3u << 20);
  WriteFile(scenes() / "big.glb", big);
  const int port = StartServer();
  auto client = MakeClient(port);
  const std::string whole = "0-" + std::to_string(big.size() - 1);
  for (const int count : {12, 200}) {
    std::string ranges = "bytes=" + whole;
    for (int i = 1; i < count; ++i) ranges += "," + whole;
    const httplib::Result res = client->Get("/scenes/big.glb", {{"Range", ranges}});
    ASSERT_TRUE(res) << count << " ranges: " << httplib::to_string(res.error());
    EXPECT_TRUE(res->status == 200 || res->status == 206) << count << ": " << res->status;
    EXPECT_LE(res->body.size(), big.size() + 4096) << count << " overlapping whole-file ranges";
    EXPECT_TRUE(res->body.find(big) != std::string::npos) << count << ": the file's bytes differ";
  }
}

TEST_F(StaticServerTest, TooManyRangesGetTheWholeFile) {
  const int port = StartServer();
  auto client = MakeClient(port);
  // 20 disjoint one-byte ranges (over the cap of 16): the Range header is ignored.
  std::string ranges = "bytes=0-0";
  for (int i = 1; i < 20; ++i) ranges += "," + std::to_string(2 * i) + "-" + std::to_string(2 * i);
  httplib::Result res = client->Get("/scenes/room.glb", {{"Range", ranges}});
  ASSERT_TRUE(res) << httplib::to_string(res.error());
  EXPECT_EQ(res->status, 200);
  EXPECT_TRUE(res->body == glb_);
  // A Range header of thousands of ranges (which httplib's recursive regex parser would run out
  // of stack on) is ignored too.
  ranges = "bytes=0-1";
  for (int i = 1; i < 1900; ++i) ranges += ",0-1";
  res = client->Get("/scenes/room.glb", {{"Range", ranges}});
  ASSERT_TRUE(res) << httplib::to_string(res.error());
  EXPECT_EQ(res->status, 200);
  EXPECT_TRUE(res->body == glb_);
}

TEST_F(StaticServerTest, SceneIndexCleansNamesForDisplay) {
  WriteFile(scenes() / "xss.json",
            R"({"format": "eyelevel-scene", "name": "<img src=x onerror=alert(1)> & co"})");
  // ESC, BEL, a line break, a tab, a right-to-left override and a C1 control (NEL).
  WriteFile(scenes() / "ctrl.json", R"({"format": "eyelevel-scene", "name": )"
                                    R"("Red\u001b[31m  room\u0007\nsecond\tline\u202e\u0085"})");
  WriteFile(scenes() / "long.json",
            R"({"format": "eyelevel-scene", "name": ")" + std::string(5000, 'x') + R"("})");
  std::string accents;
  for (int i = 0; i < 200; ++i) accents += "\xc3\xa9";  // 200 x U+00E9
  WriteFile(scenes() / "accents.json",
            R"({"format": "eyelevel-scene", "name": ")" + accents + R"("})");
  WriteFile(scenes() / "blank.json", R"({"format": "eyelevel-scene", "name": " \u0001\t "})");
  WriteFile(scenes() / "caf\xe9.json", R"({"format": "eyelevel-scene"})");  // Latin-1 file name

  const std::string body = SceneIndexJson(scenes());
  EXPECT_EQ(body.find_first_of("<>&"), std::string::npos) << body;
  const nlohmann::json index = nlohmann::json::parse(body);
  std::map<std::string, std::string> names;
  for (const auto& scene : index["scenes"]) {
    names[scene["manifest"].get<std::string>()] = scene["name"].get<std::string>();
  }
  EXPECT_EQ(names["/scenes/xss.json"], "<img src=x onerror=alert(1)> & co");
  EXPECT_EQ(names["/scenes/ctrl.json"], "Red[31m room second line");
  EXPECT_EQ(names["/scenes/long.json"], std::string(120, 'x'));
  EXPECT_EQ(names["/scenes/accents.json"], accents.substr(0, 240));
  EXPECT_EQ(names["/scenes/blank.json"], "blank");
  EXPECT_EQ(names["/scenes/caf%E9.json"], "caf\xef\xbf\xbd");
  EXPECT_EQ(names["/scenes/room.json"], "Living room");
  EXPECT_EQ(names.size(), 7u) << body;
}

TEST_F(StaticServerTest, AnswersPromptlyWhileAHundredSlowClientsAreConnected) {
  const int port = StartServer();
  const auto slow = OpenSlowClients(port, 100);
  for (int round = 0; round < 3; ++round) {
    // Every slow client sends one more header line, then a normal client asks.
    for (const auto& client : slow) client->Send("X-More: " + std::to_string(round) + "\r\n");
    const auto start = Clock::now();
    const std::string response = RawGet(port, "/scenes/room.glb");
    const auto elapsed = Clock::now() - start;
    EXPECT_EQ(StatusOf(response), 200) << "round " << round;
    EXPECT_LT(elapsed, milliseconds(1000)) << "round " << round;
  }
}

TEST_F(StaticServerTest, DropsAClientThatTricklesItsHeadPastTheHeadTimeout) {
  ServeOptions options = Options();
  options.head_timeout_ms = 1000;
  const int port = StartServer(options);
  RawConnection client(port);
  ASSERT_TRUE(client.connected());
  const auto start = Clock::now();
  ASSERT_TRUE(client.Send("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Trickle: "));
  // One byte every 100 ms: each read waits far less than any per-read timeout.
  std::string received;
  bool closed = false;
  for (int i = 0; i < 40 && !closed; ++i) {
    client.Send("a");
    closed = client.WaitClosed(milliseconds(100), &received);
  }
  const auto elapsed = Clock::now() - start;
  ASSERT_TRUE(closed) << "still connected after 4 s of trickling";
  EXPECT_GE(elapsed, milliseconds(900));
  EXPECT_LT(elapsed, milliseconds(3000));
  EXPECT_EQ(StatusOf(received), 408) << received;
}

TEST_F(StaticServerTest, AtTheConnectionLimitNewClientsTakeTheOldestIdleOnesPlace) {
  ServeOptions options = Options();
  options.max_connections = 8;
  const int port = StartServer(options);
  const auto idle = OpenSlowClients(port, 20);
  for (int i = 0; i < 3; ++i) {
    const auto start = Clock::now();
    EXPECT_EQ(StatusOf(RawGet(port, "/")), 200) << "request " << i;
    EXPECT_LT(Clock::now() - start, milliseconds(1000)) << "request " << i;
  }
  // The first idle clients made room; the newest ones are still waiting.
  EXPECT_TRUE(idle.front()->WaitClosed(milliseconds(1000))) << "the oldest idle client stayed";
  EXPECT_FALSE(idle.back()->WaitClosed(milliseconds(10))) << "the newest idle client was dropped";
}

TEST_F(StaticServerTest, RefusesOversizedRequestHeads) {
  const int port = StartServer();
  // A request line that never ends, then a header that never ends.
  std::string response =
      RawExchange("127.0.0.1", port, "GET /" + std::string(40000, 'a') + " HTTP/1.1");
  EXPECT_EQ(StatusOf(response), 414) << response.substr(0, 200);
  response = RawExchange("127.0.0.1", port,
                         "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Big: " + std::string(40000, 'b'));
  EXPECT_EQ(StatusOf(response), 431) << response.substr(0, 200);
  // The server still answers.
  EXPECT_EQ(StatusOf(RawGet(port, "/")), 200);
}

TEST_F(StaticServerTest, KeepsConnectionsAliveAndAnswersPipelinedRequests) {
  const int port = StartServer();
  auto client = MakeClient(port);
  client->set_keep_alive(true);
  for (int i = 0; i < 5; ++i) {
    const httplib::Result res = client->Get(i % 2 ? "/assets/app.js" : "/scenes/room.glb");
    ASSERT_TRUE(res) << i << ": " << httplib::to_string(res.error());
    EXPECT_EQ(res->status, 200) << i;
  }
  // Two requests in one packet get two responses, in order.
  const std::string response =
      RawExchange("127.0.0.1", port,
                  "GET /assets/app.js HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"
                  "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  const size_t js = response.find("console.log('viewer');");
  const size_t html = response.find(kIndexHtml);
  ASSERT_NE(js, std::string::npos) << response;
  ASSERT_NE(html, std::string::npos) << response;
  EXPECT_LT(js, html);
  EXPECT_EQ(response.rfind("HTTP/1.1 200", 0), 0u);
  EXPECT_NE(response.find("HTTP/1.1 200", js), std::string::npos);
}

TEST_F(StaticServerTest, StopReturnsPromptlyWithSlowClientsAndStalledDownloads) {
  WriteFile(scenes() / "huge.glb", std::string(32u << 20, 'g'));
  const int port = StartServer();
  auto slow = OpenSlowClients(port, 50);
  // Downloads that are never read: their responses are stuck in the middle.
  std::vector<std::unique_ptr<RawConnection>> stalled;
  for (int i = 0; i < 2; ++i) {
    stalled.push_back(std::make_unique<RawConnection>(port, 4096));
    EXPECT_TRUE(stalled.back()->Send("GET /scenes/huge.glb HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));
  }
  std::this_thread::sleep_for(milliseconds(200));
  EXPECT_EQ(StatusOf(RawGet(port, "/")), 200);

  std::atomic<bool> stopped{false};
  const auto start = Clock::now();
  std::thread stopper([&] {
    server_->Stop();
    stopped = true;
  });
  while (!stopped && Clock::now() - start < milliseconds(2000)) {
    std::this_thread::sleep_for(milliseconds(10));
  }
  const auto elapsed = Clock::now() - start;
  const bool in_time = stopped;
  // Let a server that does wait for its clients finish, so the test ends either way.
  slow.clear();
  stalled.clear();
  stopper.join();
  EXPECT_TRUE(in_time) << "Stop() took over 2 s";
  EXPECT_LT(elapsed, milliseconds(2000));
  EXPECT_FALSE(server_->IsRunning());
  EXPECT_EQ(RawGet(port, "/"), "") << "still listening after Stop()";
}

TEST_F(StaticServerTest, RunServeStopsWithinTwoSecondsOfSigtermWhileSlowClientsWait) {
  const ServeOptions options = OptionsOnAFreePort();
  const BlockSigterm block;
  std::atomic<bool> returned{false};
  std::atomic<int> status{-1};
  Clock::time_point signalled;
  std::thread helper([&] {
    const auto deadline = Clock::now() + std::chrono::seconds(10);
    while (status != 200 && Clock::now() < deadline) {
      status = StatusOf(RawGet(options.port, "/"));
      if (status != 200) std::this_thread::sleep_for(milliseconds(20));
    }
    auto slow = OpenSlowClients(options.port, 50);
    std::this_thread::sleep_for(milliseconds(100));
    signalled = Clock::now();
    kill(getpid(), SIGTERM);
    // Keep the slow clients connected until RunServe returns (or 3 s have passed).
    while (!returned && Clock::now() - signalled < std::chrono::seconds(3)) {
      std::this_thread::sleep_for(milliseconds(10));
    }
  });
  const int rc = RunServe(options);
  const auto stopped = Clock::now();
  returned = true;
  helper.join();
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(status, 200);
  EXPECT_LT(stopped - signalled, milliseconds(2000)) << "RunServe took over 2 s after SIGTERM";
  EXPECT_EQ(RawGet(options.port, "/"), "") << "still listening after SIGTERM";
}

TEST_F(StaticServerTest, RejectsNonPositiveLimits) {
  for (const auto& [field, set] : std::vector<std::pair<std::string, void (*)(ServeOptions&)>>{
           {"head_timeout_ms", [](ServeOptions& o) { o.head_timeout_ms = 0; }},
           {"io_timeout_ms", [](ServeOptions& o) { o.io_timeout_ms = -1; }},
           {"max_connections", [](ServeOptions& o) { o.max_connections = 0; }},
           {"threads", [](ServeOptions& o) { o.threads = -2; }}}) {
    ServeOptions options = Options();
    set(options);
    const std::string message = ErrorMessage([&] { options.Check(); });
    EXPECT_NE(message.find(field), std::string::npos) << message;
  }
}

TEST(ContentTypeForTest, MapsExtensionsCaseInsensitively) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"index.html", "text/html; charset=utf-8"},
      {"main.js", "text/javascript; charset=utf-8"},
      {"worker.mjs", "text/javascript; charset=utf-8"},
      {"style.css", "text/css; charset=utf-8"},
      {"scene.json", "application/json"},
      {"scene.glb", "model/gltf-binary"},
      {"SCENE.GLB", "model/gltf-binary"},
      {"scene.gltf", "model/gltf+json"},
      {"buffer.bin", "application/octet-stream"},
      {"a.png", "image/png"},
      {"a.jpg", "image/jpeg"},
      {"a.JPEG", "image/jpeg"},
      {"a.webp", "image/webp"},
      {"icon.svg", "image/svg+xml"},
      {"favicon.ico", "image/x-icon"},
      {"draco.wasm", "application/wasm"},
      {"notes.txt", "text/plain; charset=utf-8"},
      {"main.js.map", "application/json"},
      {"archive.xyz", "application/octet-stream"},
      {"README", "application/octet-stream"},
  };
  for (const auto& [file, type] : cases) EXPECT_EQ(ContentTypeFor(file), type) << file;
}

}  // namespace
}  // namespace eyelevel
