#include "eyelevel/tools/parse.h"

#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "eyelevel/util/error.h"
#include "eyelevel/util/limits.h"

namespace eyelevel {

PixelSize ParsePixelSize(const std::string& text, const std::string& option) {
  PixelSize size;
  char x = 0, tail = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &size.width, &x, &size.height, &tail) != 3 ||
      (x != 'x' && x != 'X') || size.width <= 0 || size.height <= 0) {
    throw Error(option + " '" + text + "': expected WxH, e.g. 2048x1024");
  }
  CheckImageSize(size.width, size.height, option + " " + text);
  return size;
}

std::vector<std::string> SplitCommas(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream stream(text);
  for (std::string part; std::getline(stream, part, ',');) {
    if (!part.empty()) parts.push_back(part);
  }
  return parts;
}

std::vector<double> ParseNumberList(const std::string& text, const std::string& option) {
  std::vector<double> values;
  for (const std::string& part : SplitCommas(text)) {
    try {
      size_t used = 0;
      values.push_back(std::stod(part, &used));
      if (used != part.size()) throw std::invalid_argument(part);
    } catch (const std::logic_error&) {
      throw Error(option + " '" + text +
                  "': expected numbers separated by commas, e.g. -0.25,0.25");
    }
  }
  if (values.empty()) throw Error(option + " is empty");
  return values;
}

}  // namespace eyelevel
