// The batch options every many-file command shares (commands.h).
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "eyelevel/tools/commands.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/log.h"

namespace eyelevel {

void AddBatchOptions(CLI::App* cmd, BatchArgs& args, const std::string& name_help,
                     const std::string& recursive_help, const std::string& force_help) {
  cmd->add_option("--output-dir", args.options.output_dir,
                  "Batch: write every output into this existing folder, named by --name");
  cmd->add_option("--name", args.options.name_template, "Batch: " + name_help);
  cmd->add_flag("--recursive", args.options.recursive, "Batch: " + recursive_help);
  cmd->add_flag("--force", args.options.force, "Batch: " + force_help);
  cmd->add_flag("--json", args.json,
                "Batch: print the report as JSON on stdout (done, skipped, failed, seconds, and "
                "per file: input, output, status, error, seconds; adapt adds hole_fraction)");
}

bool IsBatch(const BatchArgs& args, const std::vector<std::filesystem::path>& inputs,
             const std::filesystem::path& output) {
  std::error_code ec;
  return !args.options.output_dir.empty() || inputs.size() > 1 ||
         (inputs.size() == 1 && output.empty() &&
          std::filesystem::is_directory(inputs.front(), ec) &&
          !std::filesystem::exists(inputs.front() / "manifest.json", ec));
}

void RefuseBatchOptions(const BatchArgs& args) {
  if (args.json || args.options.recursive || args.options.force ||
      !args.options.name_template.empty()) {
    throw Error("--json, --recursive, --force and --name belong to a batch (--output-dir)");
  }
}

void RefuseSingleOutput(const std::filesystem::path& output) {
  if (!output.empty()) {
    throw Error("-o names one output; for several inputs or a folder use --output-dir");
  }
}

void FinishBatch(const BatchReport& report, const BatchArgs& args, const std::string& noun) {
  spdlog::info("batch: {} done, {} skipped (already done), {} failed, in {:.1f} s", report.done,
               report.skipped, report.failed, report.seconds);
  if (args.json) std::printf("%s\n", BatchReportJson(report).dump(2).c_str());
  if (report.failed > 0) {
    throw Error(std::to_string(report.failed) + " of " + std::to_string(report.items.size()) + " " +
                noun + " failed (listed above)");
  }
}

}  // namespace eyelevel
