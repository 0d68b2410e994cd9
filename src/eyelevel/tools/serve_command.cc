// `eyelevel serve`: a local web server for the web/VR viewer and the scenes exported for it.

#include <memory>
#include <string>

#include "eyelevel/serve/static_server.h"
#include "eyelevel/tools/commands.h"

namespace eyelevel {

void RegisterServeCommand(CLI::App& app) {
  auto options = std::make_shared<ServeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "serve",
      "Serve the web/VR viewer and a folder of exported scenes over HTTP: the viewer at /, the "
      "folder's files under /scenes/, and a listing of its scene manifests at "
      "/scenes/index.json (regenerated on each request, so re-exported scenes show up on "
      "reload). Only this machine can connect unless --host says otherwise. Ctrl-C stops.\n"
      "Example: eyelevel serve out/scenes  then open http://127.0.0.1:8080/");
  cmd->add_option("dir", options->scenes_dir, "Folder of exported scenes (manifests and .glb)")
      ->required();
  cmd->add_option("--port", options->port, "TCP port to listen on (0 picks a free one)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  cmd->add_option("--host", options->host,
                  "Address to listen on; 0.0.0.0 lets other machines (a standalone headset) "
                  "connect")
      ->capture_default_str();
  cmd->add_option("--viewer", options->viewer_dir,
                  "Folder of the built viewer, with index.html (default: $EYELEVEL_VIEWER_DIR, "
                  "else web/dist next to the binary or in the source tree)");
  cmd->callback([options] { RunServe(*options); });
}

}  // namespace eyelevel
