// Parsers for the option values the subcommands share. Each throws Error naming the option and
// showing an example of the expected form.
#pragma once

#include <string>
#include <vector>

namespace eyelevel {

struct PixelSize {
  int width = 0;
  int height = 0;
};

// "2048x1024" -> {2048, 1024}; both sides positive and the area within MaxImagePixels().
PixelSize ParsePixelSize(const std::string& text, const std::string& option);

// "a,b,c" -> {"a", "b", "c"} (empty parts dropped).
std::vector<std::string> SplitCommas(const std::string& text);

// "-0.25,0.25" -> {-0.25, 0.25}.
std::vector<double> ParseNumberList(const std::string& text, const std::string& option);

}  // namespace eyelevel
