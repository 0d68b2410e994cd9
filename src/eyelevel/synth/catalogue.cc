#include "eyelevel/synth/catalogue.h"

#include <spdlog/spdlog.h>
#include <zip.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <utility>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <tiny_obj_loader.h>
#pragma GCC diagnostic pop

#include "eyelevel/image/io.h"
#include "eyelevel/util/error.h"

namespace eyelevel {

namespace {

constexpr const char* kPropertiesName = "PluginFurnitureCatalog.properties";
constexpr const char* kDefaultFolder = "/usr/share/sweethome3d/furniture";
// Largest zip entry read into memory (a guard against corrupt size fields).
constexpr uint64_t kMaxEntryBytes = uint64_t{1} << 30;

// ---------------------------------------------------------------------------------------------
// Text helpers

std::string Lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

std::string_view Trim(std::string_view text) {
  const char* space = " \t\r\n\f";
  const size_t begin = text.find_first_not_of(space);
  if (begin == std::string_view::npos) return {};
  const size_t end = text.find_last_not_of(space);
  return text.substr(begin, end - begin + 1);
}

bool EndsWith(std::string_view text, std::string_view suffix) {
  return text.size() >= suffix.size() && text.substr(text.size() - suffix.size()) == suffix;
}

void AppendUtf8(uint32_t code, std::string* out) {
  if (code < 0x80) {
    out->push_back(static_cast<char>(code));
  } else if (code < 0x800) {
    out->push_back(static_cast<char>(0xC0 | (code >> 6)));
    out->push_back(static_cast<char>(0x80 | (code & 0x3F)));
  } else if (code < 0x10000) {
    out->push_back(static_cast<char>(0xE0 | (code >> 12)));
    out->push_back(static_cast<char>(0x80 | ((code >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (code & 0x3F)));
  } else {
    out->push_back(static_cast<char>(0xF0 | (code >> 18)));
    out->push_back(static_cast<char>(0x80 | ((code >> 12) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | ((code >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (code & 0x3F)));
  }
}

// Whether `text` is well-formed UTF-8 (ASCII included).
bool IsUtf8(std::string_view text) {
  size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    size_t extra = 0;
    if (c < 0x80) {
      extra = 0;
    } else if ((c & 0xE0) == 0xC0 && c >= 0xC2) {
      extra = 1;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2;
    } else if ((c & 0xF8) == 0xF0 && c <= 0xF4) {
      extra = 3;
    } else {
      return false;
    }
    if (i + extra >= text.size() && extra > 0) return false;
    for (size_t k = 1; k <= extra; ++k) {
      if ((static_cast<unsigned char>(text[i + k]) & 0xC0) != 0x80) return false;
    }
    i += extra + 1;
  }
  return true;
}

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// Resolves the escapes of a Java properties key or value (\t \n \r \f, \uXXXX, \x = x) and
// re-encodes it as UTF-8; raw bytes are taken as UTF-8 when `utf8`, else as ISO 8859-1.
std::string Unescape(std::string_view text, bool utf8) {
  std::string out;
  out.reserve(text.size());
  uint32_t pending_high = 0;  // A UTF-16 high surrogate waiting for its low half.
  auto emit = [&](uint32_t code) {
    if (pending_high != 0) {
      if (code >= 0xDC00 && code <= 0xDFFF) {
        AppendUtf8(0x10000 + ((pending_high - 0xD800) << 10) + (code - 0xDC00), &out);
        pending_high = 0;
        return;
      }
      AppendUtf8(0xFFFD, &out);
      pending_high = 0;
    }
    if (code >= 0xD800 && code <= 0xDBFF) {
      pending_high = code;
    } else if (code >= 0xDC00 && code <= 0xDFFF) {
      AppendUtf8(0xFFFD, &out);
    } else {
      AppendUtf8(code, &out);
    }
  };
  for (size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\\' && i + 1 < text.size()) {
      const char e = text[++i];
      switch (e) {
        case 't':
          emit('\t');
          break;
        case 'n':
          emit('\n');
          break;
        case 'r':
          emit('\r');
          break;
        case 'f':
          emit('\f');
          break;
        case 'u': {
          uint32_t code = 0;
          bool valid = i + 4 < text.size();
          for (size_t k = 1; valid && k <= 4; ++k) {
            const int h = HexValue(text[i + k]);
            if (h < 0) valid = false;
            code = code * 16 + static_cast<uint32_t>(h);
          }
          if (valid) {
            emit(code);
            i += 4;
          } else {
            emit('u');  // Malformed: keep the letter, as a lenient reader.
          }
          break;
        }
        default:
          emit(static_cast<unsigned char>(e));
          break;
      }
    } else if (c == '\\') {
      // A lone trailing backslash: dropped (a continuation handled by the caller).
    } else if (c >= 0x80 && utf8) {
      if (pending_high != 0) emit(0xFFFD);
      out.push_back(static_cast<char>(c));
    } else {
      emit(c);
    }
  }
  if (pending_high != 0) AppendUtf8(0xFFFD, &out);
  return out;
}

// Parses a Java .properties file (logical lines, continuations, # and ! comments, key
// separators '=', ':' or white space). Later keys override earlier ones, as in Java.
std::map<std::string, std::string> ParseProperties(std::string_view text) {
  const bool utf8 = IsUtf8(text);
  std::map<std::string, std::string> properties;
  size_t pos = 0;
  auto next_line = [&](std::string_view* line) {
    if (pos >= text.size()) return false;
    size_t end = text.find_first_of("\r\n", pos);
    if (end == std::string_view::npos) end = text.size();
    *line = text.substr(pos, end - pos);
    pos = end;
    if (pos < text.size() && text[pos] == '\r') {
      ++pos;
      if (pos < text.size() && text[pos] == '\n') ++pos;
    } else if (pos < text.size()) {
      ++pos;  // '\n'
    }
    return true;
  };
  auto ends_with_continuation = [](std::string_view line) {
    size_t backslashes = 0;
    while (backslashes < line.size() && line[line.size() - 1 - backslashes] == '\\') ++backslashes;
    return backslashes % 2 == 1;
  };
  std::string_view line;
  while (next_line(&line)) {
    const size_t first = line.find_first_not_of(" \t\f");
    if (first == std::string_view::npos) continue;
    if (line[first] == '#' || line[first] == '!') continue;
    std::string logical(line.substr(first));
    while (ends_with_continuation(logical)) {
      logical.pop_back();
      std::string_view more;
      if (!next_line(&more)) break;
      const size_t start = more.find_first_not_of(" \t\f");
      if (start != std::string_view::npos) logical.append(more.substr(start));
    }
    // Split the key at the first unescaped separator.
    size_t key_end = 0;
    while (key_end < logical.size()) {
      const char c = logical[key_end];
      if (c == '\\') {
        key_end += 2;
        continue;
      }
      if (c == '=' || c == ':' || c == ' ' || c == '\t' || c == '\f') break;
      ++key_end;
    }
    key_end = std::min(key_end, logical.size());
    size_t value_start = key_end;
    while (value_start < logical.size() &&
           (logical[value_start] == ' ' || logical[value_start] == '\t' ||
            logical[value_start] == '\f')) {
      ++value_start;
    }
    if (value_start < logical.size() &&
        (logical[value_start] == '=' || logical[value_start] == ':')) {
      ++value_start;
      while (value_start < logical.size() &&
             (logical[value_start] == ' ' || logical[value_start] == '\t' ||
              logical[value_start] == '\f')) {
        ++value_start;
      }
    }
    const std::string_view view(logical);
    properties[Unescape(view.substr(0, key_end), utf8)] = Unescape(view.substr(value_start), utf8);
  }
  return properties;
}

std::optional<float> ParseFloat(std::string_view text) {
  text = Trim(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  float value = 0.0f;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

// "modelRotation": 9 numbers, row-major; nullopt when malformed or singular.
std::optional<Eigen::Matrix3f> ParseRotation(std::string_view text) {
  std::istringstream in{std::string(text)};
  Eigen::Matrix3f m;
  for (int i = 0; i < 9; ++i) {
    std::string token;
    if (!(in >> token)) return std::nullopt;
    const std::optional<float> v = ParseFloat(token);
    if (!v) return std::nullopt;
    m(i / 3, i % 3) = *v;
  }
  std::string extra;
  if (in >> extra) return std::nullopt;
  if (!(std::abs(m.determinant()) > 1e-6f)) return std::nullopt;
  return m;
}

// ---------------------------------------------------------------------------------------------
// Zip paths

// Joins and normalises a path inside a zip: '\' becomes '/', "." and ".." are resolved.
std::string NormaliseZipPath(std::string_view path) {
  std::string unified(path);
  std::replace(unified.begin(), unified.end(), '\\', '/');
  std::vector<std::string> parts;
  std::istringstream in(unified);
  std::string part;
  while (std::getline(in, part, '/')) {
    if (part.empty() || part == ".") continue;
    if (part == "..") {
      if (!parts.empty()) parts.pop_back();
      continue;
    }
    parts.push_back(part);
  }
  std::string out;
  for (const std::string& p : parts) {
    if (!out.empty()) out.push_back('/');
    out += p;
  }
  return out;
}

// The folder of a zip path, with a trailing '/' ("" at the root).
std::string ZipFolder(const std::string& path) {
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

// Whether a file name taken from an MTL file is an absolute path (Unix, or a Windows drive).
bool IsAbsoluteName(std::string_view name) {
  if (!name.empty() && (name.front() == '/' || name.front() == '\\')) return true;
  return name.size() >= 2 && name[1] == ':' &&
         ((name[0] >= 'A' && name[0] <= 'Z') || (name[0] >= 'a' && name[0] <= 'z'));
}

std::string BaseName(std::string_view name) {
  std::string unified(name);
  std::replace(unified.begin(), unified.end(), '\\', '/');
  const size_t slash = unified.rfind('/');
  return slash == std::string::npos ? unified : unified.substr(slash + 1);
}

// ---------------------------------------------------------------------------------------------
// Labels

// " word word " of a name or category: lower-case ASCII, split at anything but letters, digits
// and non-ASCII bytes.
std::string Words(std::string_view text) {
  std::string out = " ";
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    const bool word_char =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c >= 0x80;
    if (word_char) {
      out.push_back(static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c));
    } else if (out.back() != ' ') {
      out.push_back(' ');
    }
  }
  if (out.back() != ' ') out.push_back(' ');
  return out;
}

// Whether `words` (from Words()) holds one of the comma-separated `keys` as whole words; a key
// also matches its plural with "s" or "es". Keys are lower case and may hold several words
// ("street lamp").
bool HasAny(const std::string& words, std::string_view keys) {
  while (!keys.empty()) {
    const size_t comma = keys.find(',');
    const std::string_view key = Trim(keys.substr(0, comma));
    keys = comma == std::string_view::npos ? std::string_view() : keys.substr(comma + 1);
    for (const std::string_view suffix : {"", "s", "es"}) {
      std::string needle = " ";
      needle.append(key);
      needle.append(suffix);
      needle.push_back(' ');
      if (words.find(needle) != std::string::npos) return true;
    }
  }
  return false;
}

}  // namespace

uint8_t CatalogueLabel(const std::string& category, const std::string& name,
                       const Eigen::Vector3f& size_m) {
  const std::string cat = Words(category);
  const std::string words = Words(name);
  const float largest = size_m.maxCoeff();
  const bool exterior = cat == " exterior ";

  // Whole categories.
  if (cat == " characters ") return 8;
  if (cat == " vehicles ") return 9;
  if (cat == " doors and windows " || cat == " staircases " || cat == " staircase ") return 10;

  // Markings painted on the ground outdoors: floor / ground.
  if (exterior &&
      HasAny(words, "parking slot, pedestrian crossing, arrow, sidewalk, road marking, pavement")) {
    return 1;
  }

  // Vegetation, in any room.
  if (HasAny(words,
             "tree, plant, flower, bush, hedge, palm, grass, lawn, shrub, bamboo, cactus, ficus, "
             "yucca, orchid, tulip, lily, spathiphyllum, bonsai, succulent, acacia, cypress, pine, "
             "poplar, maple, beech, blossom, fern, ivy, bouquet")) {
    return 7;
  }

  // Structure: fences, gates, columns, poles (street lights included), rails, chimneys, pools.
  if (HasAny(words,
             "fence, gate, column, pillar, pole, lamppost, lamp post, railing, rail, balustrade, "
             "chimney, fireplace, street lamp, street light, park light, swimming pool, goal") ||
      (exterior && HasAny(words, "wall"))) {
    return 10;
  }

  // Rugs and carpets.
  if (HasAny(words, "rug, carpet, doormat, bathmat, mat, tatami")) return 6;

  // Lamps and lights.
  if (cat == " lights " ||
      HasAny(words, "lamp, light, lantern, chandelier, candle, flashlight, spotlight, sconce")) {
    return 6;
  }

  // Vehicles outside their category (toy models are caught by the size rule below).
  if (largest >= 0.35f &&
      HasAny(words, "motorbike, motorcycle, rowboat, boat, car, bicycle, truck, tractor")) {
    return 9;
  }

  // Small items.
  if (largest < 0.35f) return 6;
  if (HasAny(words, "table fan, table tennis bat, shower head, tv remote")) return 6;

  // Furniture, fixtures and large appliances.
  if (HasAny(words,
             "bed, sofa, couch, armchair, chair, stool, bench, table, desk, cabinet, cupboard, "
             "wardrobe, bookcase, shelves, shelf, dresser, chest, sideboard, piano, bath, bathtub, "
             "vanity, washbasin, basin, urinal, bidet, shower stall, shower door, shower cabin, "
             "fridge, refrigerator, freezer, oven, stove, cooktop, hood, sink, island, washing "
             "machine, dryer, dishwasher, futon, crib, mattress, ottoman, puff, pouf, treadmill, "
             "workbench, fitness, flipper, pinball, trunk, trunck, indoor bike, jacuzzi, hut, "
             "tent, barnum, dog house, swing, seesaw, trampoline, hammock, sandpit, children game, "
             "fountain, diving board, lounge, wheelchair, shipping container, safe, tv stand, "
             "counter, locker room")) {
    return 5;
  }

  // Objects: appliances, electronics, clothes, containers, tools, decoration.
  if (HasAny(words,
             "tv, television, phone, telephone, bottle, glass, cup, mug, plate, bowl, basket, "
             "crate, barrel, bag, backpack, trash, trashcan, bin, dustbin, curtain, blind, "
             "radiator, heater, furnace, air conditioning, fan, speaker, stereo, radio, amplifier, "
             "printer, scanner, computer, laptop, imac, ibook, keyboard, guitar, aquarium, "
             "projector, player, playstation, clock, clothes, dress, jacket, hat, helmet, cap, "
             "suit, suitcase, briefcase, trousers, skirt, short, sneakers, shoe, toy, doll, teddy, "
             "horse, xylophone, mailbox, letter, hydrant, reel, rock, snowman, wheelbarrow, mower, "
             "ladder, pallet, log, extinguisher, sign, camera, cctv, brush, towel, faucet, tap, "
             "soap, coffee, microwave, fryer, bread, broom, shovel, tool, tray, knife, cooler, "
             "intercom, ball, vase, frame, book")) {
    return 6;
  }

  // What a category holds when the name says nothing more.
  if (cat == " miscellaneous ") return 6;
  if (cat == " kitchen ") return largest < 0.5f ? 6 : 5;
  if (exterior) return largest < 0.8f ? 6 : 5;
  return 5;
}

// ---------------------------------------------------------------------------------------------
// Archive

namespace {

// An open .sh3f file. libzip archives are not thread-safe: every read locks `mutex_`.
class ZipArchive {
 public:
  ZipArchive() = default;
  ZipArchive(const ZipArchive&) = delete;
  ZipArchive& operator=(const ZipArchive&) = delete;
  ~ZipArchive() {
    if (zip_ != nullptr) zip_discard(zip_);
  }

  // Opens `path` read-only; throws Error naming it when it is missing or not a zip file.
  void Open(const std::filesystem::path& path) {
    path_ = path;
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
      throw Error(path.string() + ": furniture catalogue not found");
    }
    if (std::filesystem::is_directory(path, ec)) {
      throw Error(path.string() + ": is a folder, not a furniture catalogue (.sh3f zip file)");
    }
    int code = 0;
    zip_ = zip_open(path.c_str(), ZIP_RDONLY, &code);
    if (zip_ == nullptr) {
      zip_error_t error;
      zip_error_init_with_code(&error, code);
      const std::string message = zip_error_strerror(&error);
      zip_error_fini(&error);
      throw Error(path.string() +
                  ": not a furniture catalogue (cannot open it as a zip archive: " + message + ")");
    }
  }

  const std::filesystem::path& path() const { return path_; }

  // The bytes of entry `name` (exact name, else a case-insensitive match); nullopt when the
  // archive has no such entry. Throws Error when the entry cannot be read.
  std::optional<std::string> Read(const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex_);
    zip_int64_t index = zip_name_locate(zip_, name.c_str(), 0);
    if (index < 0) index = zip_name_locate(zip_, name.c_str(), ZIP_FL_NOCASE);
    if (index < 0) return std::nullopt;
    zip_stat_t stat;
    zip_stat_init(&stat);
    if (zip_stat_index(zip_, static_cast<zip_uint64_t>(index), 0, &stat) != 0 ||
        (stat.valid & ZIP_STAT_SIZE) == 0) {
      throw Error(path_.string() + ": cannot read " + name + ": " + zip_strerror(zip_));
    }
    if (stat.size > kMaxEntryBytes) {
      throw Error(path_.string() + ": " + name + " is too large (" +
                  ByteSizeText(static_cast<double>(stat.size)) + ")");
    }
    zip_file_t* file = zip_fopen_index(zip_, static_cast<zip_uint64_t>(index), 0);
    if (file == nullptr) {
      throw Error(path_.string() + ": cannot read " + name + ": " + zip_strerror(zip_));
    }
    std::string data(static_cast<size_t>(stat.size), '\0');
    zip_uint64_t done = 0;
    while (done < stat.size) {
      const zip_int64_t n = zip_fread(file, data.data() + done, stat.size - done);
      if (n <= 0) break;
      done += static_cast<zip_uint64_t>(n);
    }
    const std::string file_error = zip_file_strerror(file);
    zip_fclose(file);
    if (done != stat.size) {
      throw Error(path_.string() + ": cannot read " + name + ": " + file_error);
    }
    return data;
  }

  // True the first time `key` is seen (so that a warning is printed once).
  bool FirstWarning(const std::string& key) {
    std::lock_guard<std::mutex> lock(mutex_);
    return warned_.insert(key).second;
  }

 private:
  std::filesystem::path path_;
  zip_t* zip_ = nullptr;
  std::mutex mutex_;              // Guards zip_ and warned_.
  std::set<std::string> warned_;  // Texture / material paths already warned about.
};

}  // namespace

struct FurnitureCatalogue::Archive : ZipArchive {};

// ---------------------------------------------------------------------------------------------
// Mesh loading

namespace {

// Reads MTL files from the zip, relative to the OBJ's folder.
class ZipMaterialReader : public tinyobj::MaterialReader {
 public:
  ZipMaterialReader(ZipArchive* archive, std::string folder)
      : archive_(archive), folder_(std::move(folder)) {}

  bool operator()(const std::string& mat_id, std::vector<tinyobj::material_t>* materials,
                  std::map<std::string, int>* mat_map, std::string* warn,
                  std::string* err) override {
    const std::string name = NormaliseZipPath(folder_ + mat_id);
    std::optional<std::string> text = archive_->Read(name);
    if (!text) {
      missing_.push_back(name);
      return false;
    }
    std::istringstream in(std::move(*text));
    tinyobj::LoadMtl(mat_map, materials, &in, warn, err);
    return true;
  }

  const std::vector<std::string>& missing() const { return missing_; }

 private:
  ZipArchive* archive_;
  std::string folder_;
  std::vector<std::string> missing_;
};

// 8-bit sRGB to linear, by table.
const std::array<float, 256>& SrgbTable() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = SrgbToLinear(static_cast<float>(i) / 255.0f);
    return t;
  }();
  return table;
}

// Decodes an image file held in memory into linear RGB, at most `max_size` per side;
// nullopt when OpenCV cannot decode it.
std::optional<ImageF> DecodeTexture(const std::string& bytes, int max_size) {
  if (bytes.empty()) return std::nullopt;
  const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
  cv::Mat bgr;
  try {
    bgr = cv::imdecode(buffer, cv::IMREAD_COLOR);
  } catch (const cv::Exception&) {
    return std::nullopt;
  }
  if (bgr.empty() || bgr.type() != CV_8UC3) return std::nullopt;
  const std::array<float, 256>& table = SrgbTable();
  ImageF full(bgr.cols, bgr.rows, 3);
  for (int y = 0; y < bgr.rows; ++y) {
    const uint8_t* in = bgr.ptr<uint8_t>(y);
    float* out = full.pixel(0, y);
    for (int x = 0; x < bgr.cols; ++x) {
      out[3 * x + 0] = table[in[3 * x + 2]];
      out[3 * x + 1] = table[in[3 * x + 1]];
      out[3 * x + 2] = table[in[3 * x + 0]];
    }
  }
  const int largest = std::max(full.width(), full.height());
  if (largest <= max_size) return full;
  const double scale = static_cast<double>(max_size) / largest;
  const int w = std::clamp(static_cast<int>(std::lround(full.width() * scale)), 1, max_size);
  const int h = std::clamp(static_cast<int>(std::lround(full.height() * scale)), 1, max_size);
  ImageF small(w, h, 3);
  const cv::Mat src(full.height(), full.width(), CV_32FC3, full.data());
  cv::Mat dst(h, w, CV_32FC3, small.data());
  cv::resize(src, dst, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  EL_CHECK(dst.data == reinterpret_cast<uchar*>(small.data()));
  return small;
}

Eigen::Vector3f LinearColour(const tinyobj::real_t* c) {
  Eigen::Vector3f out;
  for (int i = 0; i < 3; ++i) {
    const float v = std::isfinite(c[i]) ? std::clamp(static_cast<float>(c[i]), 0.0f, 1.0f) : 0.0f;
    out[i] = SrgbToLinear(v);
  }
  return out;
}

// Vertex identity while unwrapping OBJ index triplets. `normal` >= 0: an OBJ normal index;
// kSmooth: the smoothed normal of (position, smoothing group `group`); kFlat: the face normal
// of triangle `group`.
struct VertexKey {
  static constexpr int kSmooth = -1;
  static constexpr int kFlat = -2;
  int position = 0;
  int uv = -1;
  int normal = 0;
  int64_t group = 0;
  bool operator==(const VertexKey& o) const {
    return position == o.position && uv == o.uv && normal == o.normal && group == o.group;
  }
};

struct VertexKeyHash {
  size_t operator()(const VertexKey& k) const {
    uint64_t h = static_cast<uint32_t>(k.position);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<uint32_t>(k.uv);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<uint32_t>(k.normal);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<uint64_t>(k.group);
    return static_cast<size_t>(h ^ (h >> 29));
  }
};

// One triangle of the OBJ before unwrapping.
struct RawTriangle {
  std::array<tinyobj::index_t, 3> corners;
  unsigned int smoothing_group = 0;
  int material = -1;            // Index into the compacted material list.
  Eigen::Vector3d face_normal;  // Area-weighted (unnormalised), OBJ frame.
};

ModelMesh BuildMesh(ZipArchive& archive, const CatalogueEntry& entry, int max_texture_size) {
  const std::string where = archive.path().string() + ": model " + entry.model_path;

  // Parse the OBJ (and its MTL files, through the zip).
  std::optional<std::string> obj = archive.Read(entry.model_path);
  if (!obj) throw Error(where + " (" + entry.id + ") is missing from the catalogue");
  const std::string folder = ZipFolder(entry.model_path);
  ZipMaterialReader reader(&archive, folder);
  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> obj_materials;
  std::string warn, err;
  bool ok = false;
  {
    std::istringstream in(std::move(*obj));
    obj.reset();
    ok = tinyobj::LoadObj(&attrib, &shapes, &obj_materials, &warn, &err, &in, &reader,
                          /*triangulate=*/true, /*default_vcols_fallback=*/false);
  }
  if (!ok) throw Error(where + ": cannot parse the OBJ: " + OneLine(err));
  for (const std::string& missing : reader.missing()) {
    if (archive.FirstWarning(missing)) {
      spdlog::warn("{}: material file {} is missing; default material used", where, missing);
    }
  }

  // Collect the triangles with valid position indices; compact the materials to those used.
  const int num_positions = static_cast<int>(attrib.vertices.size() / 3);
  const int num_normals = static_cast<int>(attrib.normals.size() / 3);
  const int num_uvs = static_cast<int>(attrib.texcoords.size() / 2);
  auto position = [&](int i) {
    return Eigen::Vector3d(attrib.vertices[3 * i], attrib.vertices[3 * i + 1],
                           attrib.vertices[3 * i + 2]);
  };
  std::vector<RawTriangle> triangles;
  std::vector<int> material_slot(obj_materials.size() + 1, -1);  // Last: default material.
  std::vector<int> slot_source;  // Per compacted material: OBJ material, or -1 (default).
  size_t dropped = 0;
  for (const tinyobj::shape_t& shape : shapes) {
    const tinyobj::mesh_t& mesh = shape.mesh;
    size_t offset = 0;
    for (size_t f = 0; f < mesh.num_face_vertices.size(); ++f) {
      const size_t count = mesh.num_face_vertices[f];
      if (offset + count > mesh.indices.size()) break;
      if (count != 3) {
        offset += count;
        ++dropped;
        continue;
      }
      RawTriangle t;
      bool valid = true;
      for (int k = 0; k < 3; ++k) {
        t.corners[k] = mesh.indices[offset + k];
        const int p = t.corners[k].vertex_index;
        if (p < 0 || p >= num_positions || !position(p).allFinite()) valid = false;
      }
      offset += 3;
      if (!valid) {
        ++dropped;
        continue;
      }
      t.smoothing_group = f < mesh.smoothing_group_ids.size() ? mesh.smoothing_group_ids[f] : 0;
      int source = f < mesh.material_ids.size() ? mesh.material_ids[f] : -1;
      if (source < 0 || source >= static_cast<int>(obj_materials.size())) source = -1;
      int& slot = material_slot[source < 0 ? obj_materials.size() : static_cast<size_t>(source)];
      if (slot < 0) {
        slot = static_cast<int>(slot_source.size());
        slot_source.push_back(source);
      }
      t.material = slot;
      const Eigen::Vector3d a = position(t.corners[0].vertex_index);
      const Eigen::Vector3d b = position(t.corners[1].vertex_index);
      const Eigen::Vector3d c = position(t.corners[2].vertex_index);
      t.face_normal = (b - a).cross(c - a);
      triangles.push_back(t);
    }
  }
  if (triangles.empty()) throw Error(where + ": the OBJ has no triangles");
  if (dropped > 0) {
    spdlog::debug("{}: {} faces with invalid vertex indices dropped", where, dropped);
  }

  // Smoothed normals for corners without an OBJ normal, per (position, smoothing group).
  auto has_normal = [&](const tinyobj::index_t& i) {
    if (i.normal_index < 0 || i.normal_index >= num_normals) return false;
    const Eigen::Vector3d n(attrib.normals[3 * i.normal_index],
                            attrib.normals[3 * i.normal_index + 1],
                            attrib.normals[3 * i.normal_index + 2]);
    return n.allFinite() && n.squaredNorm() > 1e-20;
  };
  auto smooth_key = [](int p, unsigned int group) {
    return (static_cast<uint64_t>(group) << 32) | static_cast<uint32_t>(p);
  };
  std::unordered_map<uint64_t, Eigen::Vector3d> smooth_sums;
  for (const RawTriangle& t : triangles) {
    if (t.smoothing_group == 0) continue;
    for (const tinyobj::index_t& i : t.corners) {
      if (has_normal(i)) continue;
      auto [it, inserted] = smooth_sums.try_emplace(smooth_key(i.vertex_index, t.smoothing_group),
                                                    Eigen::Vector3d::Zero());
      it->second += t.face_normal;
    }
  }

  // Unwrap the index triplets into vertices.
  ModelMesh mesh;
  std::vector<Eigen::Vector3d> positions;  // OBJ frame, double until the transform.
  std::vector<Eigen::Vector3d> normals;
  std::unordered_map<VertexKey, uint32_t, VertexKeyHash> vertex_of;
  vertex_of.reserve(triangles.size() * 2);
  mesh.indices.reserve(triangles.size() * 3);
  mesh.triangle_material.reserve(triangles.size());
  const double crease_cos = std::cos(60.0 * 3.14159265358979323846 / 180.0);
  for (size_t ti = 0; ti < triangles.size(); ++ti) {
    const RawTriangle& t = triangles[ti];
    const double face_norm = t.face_normal.norm();
    const Eigen::Vector3d face_unit = face_norm > 0 && std::isfinite(face_norm)
                                          ? Eigen::Vector3d(t.face_normal / face_norm)
                                          : Eigen::Vector3d(0, 1, 0);
    for (const tinyobj::index_t& i : t.corners) {
      VertexKey key;
      key.position = i.vertex_index;
      key.uv = i.texcoord_index >= 0 && i.texcoord_index < num_uvs ? i.texcoord_index : -1;
      Eigen::Vector3d normal;
      if (has_normal(i)) {
        key.normal = i.normal_index;
        normal = Eigen::Vector3d(attrib.normals[3 * i.normal_index],
                                 attrib.normals[3 * i.normal_index + 1],
                                 attrib.normals[3 * i.normal_index + 2]);
      } else {
        bool smooth = false;
        if (t.smoothing_group != 0) {
          const Eigen::Vector3d& sum =
              smooth_sums.at(smooth_key(i.vertex_index, t.smoothing_group));
          const double n = sum.norm();
          // Corners whose face turns away sharply from the average keep the face normal.
          if (n > 0 && std::isfinite(n) && face_unit.dot(sum / n) >= crease_cos) {
            smooth = true;
            normal = sum / n;
            key.normal = VertexKey::kSmooth;
            key.group = t.smoothing_group;
          }
        }
        if (!smooth) {
          normal = face_unit;
          key.normal = VertexKey::kFlat;
          key.group = static_cast<int64_t>(ti);
        }
      }
      auto [it, inserted] = vertex_of.try_emplace(key, static_cast<uint32_t>(positions.size()));
      if (inserted) {
        positions.push_back(position(i.vertex_index));
        normals.push_back(normal);
        mesh.uvs.push_back(key.uv >= 0 ? Eigen::Vector2f(attrib.texcoords[2 * key.uv],
                                                         attrib.texcoords[2 * key.uv + 1])
                                       : Eigen::Vector2f::Zero());
        if (!mesh.uvs.back().allFinite()) mesh.uvs.back().setZero();
      }
      mesh.indices.push_back(it->second);
    }
    mesh.triangle_material.push_back(t.material);
  }
  vertex_of = {};
  smooth_sums = {};
  triangles = {};

  // Rotate, then scale to the catalogue size: x and z centred on 0, the bottom on y = 0.
  const Eigen::Matrix3d rotation = entry.model_rotation.cast<double>();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (Eigen::Vector3d& p : positions) {
    p = rotation * p;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d extent = hi - lo;
  const Eigen::Vector3d size = entry.size_m.cast<double>();
  Eigen::Vector3d scale;
  for (int a = 0; a < 3; ++a) {
    // A flat model (no extent on an axis) keeps scale 1 there: it stays flat.
    scale[a] = extent[a] > 1e-12 * std::max(1.0, extent.maxCoeff()) ? size[a] / extent[a] : 1.0;
  }
  spdlog::debug("{}: {} triangles, {} vertices, scaled by ({:.4g}, {:.4g}, {:.4g})", where,
                mesh.triangle_material.size(), positions.size(), scale.x(), scale.y(), scale.z());
  const Eigen::Vector3d origin(0.5 * (lo.x() + hi.x()), lo.y(), 0.5 * (lo.z() + hi.z()));
  mesh.positions.resize(positions.size());
  for (size_t v = 0; v < positions.size(); ++v) {
    Eigen::Vector3d p = (positions[v] - origin).cwiseProduct(scale);
    // Exact bounds despite rounding.
    p.x() = std::clamp(p.x(), -0.5 * size.x(), 0.5 * size.x());
    p.y() = std::clamp(p.y(), 0.0, size.y());
    p.z() = std::clamp(p.z(), -0.5 * size.z(), 0.5 * size.z());
    mesh.positions[v] = p.cast<float>();
  }
  positions = {};
  // Normals by the inverse transpose of scale * rotation.
  const Eigen::Matrix3d normal_matrix = (scale.asDiagonal() * rotation).inverse().transpose();
  mesh.normals.resize(normals.size());
  for (size_t v = 0; v < normals.size(); ++v) {
    Eigen::Vector3d n = normal_matrix * normals[v];
    const double length = n.norm();
    n = length > 0 && std::isfinite(length) ? Eigen::Vector3d(n / length)
                                            : Eigen::Vector3d(0, 1, 0);
    mesh.normals[v] = n.cast<float>();
  }

  // Materials, with their textures (decoded once per path).
  std::map<std::string, int> texture_of;  // Resolved zip path -> texture index, or -1.
  auto load_texture = [&](const std::string& raw_name) -> int {
    const std::string name(Trim(raw_name));
    if (name.empty()) return -1;
    std::vector<std::string> candidates;
    if (!IsAbsoluteName(name)) candidates.push_back(NormaliseZipPath(folder + name));
    const std::string by_base = NormaliseZipPath(folder + BaseName(name));
    if (std::find(candidates.begin(), candidates.end(), by_base) == candidates.end()) {
      candidates.push_back(by_base);
    }
    for (const std::string& path : candidates) {
      const auto cached = texture_of.find(path);
      if (cached != texture_of.end()) return cached->second;
    }
    std::optional<std::string> bytes;
    std::string found;
    for (const std::string& path : candidates) {
      try {
        bytes = archive.Read(path);
      } catch (const Error& e) {
        if (archive.FirstWarning(path)) spdlog::warn("{}; material colour used", e.what());
        texture_of[path] = -1;
        return -1;
      }
      if (bytes) {
        found = path;
        break;
      }
    }
    if (!bytes) {
      if (archive.FirstWarning(candidates.front())) {
        spdlog::warn("{}: texture {} is missing from the catalogue; material colour used", where,
                     name);
      }
      texture_of[candidates.front()] = -1;
      return -1;
    }
    std::optional<ImageF> image = DecodeTexture(*bytes, max_texture_size);
    if (!image) {
      if (archive.FirstWarning(found)) {
        spdlog::warn("{}: texture {} cannot be decoded (OpenCV reads no GIF); material colour used",
                     where, found);
      }
      texture_of[found] = -1;
      return -1;
    }
    mesh.textures.push_back(std::move(*image));
    const int index = static_cast<int>(mesh.textures.size()) - 1;
    texture_of[found] = index;
    return index;
  };
  for (const int source : slot_source) {
    ModelMaterial material;
    if (source >= 0) {
      const tinyobj::material_t& m = obj_materials[static_cast<size_t>(source)];
      material.name = m.name;
      material.diffuse = LinearColour(m.diffuse);
      material.specular = LinearColour(m.specular);
      material.emission = LinearColour(m.emission);
      material.shininess = std::isfinite(m.shininess) ? std::max(0.0f, m.shininess) : 0.0f;
      material.opacity = std::isfinite(m.dissolve) ? std::clamp(m.dissolve, 0.0f, 1.0f) : 1.0f;
      material.texture = load_texture(m.diffuse_texname);
    } else {
      material.name = "default";
    }
    mesh.materials.push_back(std::move(material));
  }
  return mesh;
}

// Catalogue entries of one properties file, in the order of their numbers.
std::vector<CatalogueEntry> ReadEntries(const std::map<std::string, std::string>& properties,
                                        const std::filesystem::path& catalogue) {
  std::map<int, std::map<std::string, std::string>> numbered;
  std::string license;
  for (const auto& [key, value] : properties) {
    if (key == "license") license = value;
    const size_t hash = key.rfind('#');
    if (hash == std::string::npos || hash == 0) continue;
    int number = 0;
    const char* begin = key.data() + hash + 1;
    const char* end = key.data() + key.size();
    const auto [stop, ec] = std::from_chars(begin, end, number);
    if (ec != std::errc() || stop != end || number < 0) continue;
    numbered[number][key.substr(0, hash)] = value;
  }
  std::vector<CatalogueEntry> entries;
  size_t skipped = 0;
  for (const auto& [number, fields] : numbered) {
    auto get = [&](const char* name) -> std::string {
      const auto it = fields.find(name);
      return it == fields.end() ? std::string() : std::string(Trim(it->second));
    };
    std::string model = get("model");
    while (!model.empty() && model.front() == '/') model.erase(model.begin());
    const std::optional<float> width = ParseFloat(get("width"));
    const std::optional<float> depth = ParseFloat(get("depth"));
    const std::optional<float> height = ParseFloat(get("height"));
    if (model.empty() || !EndsWith(Lower(model), ".obj") || !width || !depth || !height ||
        *width <= 0 || *depth <= 0 || *height <= 0) {
      if (!fields.empty()) ++skipped;
      continue;
    }
    CatalogueEntry e;
    e.id = get("id");
    if (e.id.empty()) e.id = catalogue.stem().string() + "#" + std::to_string(number);
    e.name = get("name");
    e.category = get("category");
    e.creator = get("creator");
    e.license = license;
    e.catalogue = catalogue;
    e.model_path = NormaliseZipPath(model);
    e.size_m = Eigen::Vector3f(*width, *height, *depth) / 100.0f;
    if (const auto v = ParseFloat(get("elevation"))) e.elevation_m = *v / 100.0f;
    if (const auto v = ParseFloat(get("dropOnTopElevation")); v && *v >= 0) {
      e.drop_on_top_m = *v / 100.0f;
    }
    e.door_or_window = Lower(get("doorOrWindow")) == "true";
    e.staircase = !get("staircaseCutOutShape").empty();
    e.light = fields.count("lightSourceX") > 0;
    if (e.light) {
      // Space-separated lists, one value per source: x from the left side, y from the back, z from
      // the bottom of the model box, in cm; colours #RRGGBB.
      auto numbers = [&](const std::string& key) {
        std::vector<float> values;
        std::istringstream in(get(key.c_str()));
        std::string token;
        while (in >> token) {
          if (const auto v = ParseFloat(token)) values.push_back(*v);
        }
        return values;
      };
      const std::vector<float> xs = numbers("lightSourceX"), ys = numbers("lightSourceY"),
                               zs = numbers("lightSourceZ"), ds = numbers("lightSourceDiameter");
      std::istringstream colours(get("lightSourceColor"));
      for (size_t k = 0; k < xs.size() && k < ys.size() && k < zs.size(); ++k) {
        CatalogueLight light;
        light.position_m = Eigen::Vector3f(xs[k] / 100.0f - 0.5f * e.size_m.x(), zs[k] / 100.0f,
                                           ys[k] / 100.0f - 0.5f * e.size_m.z());
        if (k < ds.size() && ds[k] > 0.0f) light.diameter_m = ds[k] / 100.0f;
        std::string colour;
        if (colours >> colour && colour.size() == 7 && colour[0] == '#') {
          const unsigned long rgb = std::strtoul(colour.c_str() + 1, nullptr, 16);
          light.color = Eigen::Vector3f(SrgbToLinear(((rgb >> 16) & 255) / 255.0f),
                                        SrgbToLinear(((rgb >> 8) & 255) / 255.0f),
                                        SrgbToLinear((rgb & 255) / 255.0f));
        }
        e.lights.push_back(light);
      }
    }
    const std::string rotation = get("modelRotation");
    if (!rotation.empty()) {
      if (const auto m = ParseRotation(rotation)) {
        e.model_rotation = *m;
      } else {
        spdlog::warn("{}: entry {} has an unusable modelRotation \"{}\"; ignored",
                     catalogue.string(), e.id, rotation);
      }
    }
    e.label = CatalogueLabel(e.category, e.name, e.size_m);
    entries.push_back(std::move(e));
  }
  if (skipped > 0) {
    spdlog::debug("{}: {} entries without an OBJ model or a size skipped", catalogue.string(),
                  skipped);
  }
  return entries;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// FurnitureCatalogue

FurnitureCatalogue::FurnitureCatalogue() : mutex_(std::make_unique<std::mutex>()) {}
FurnitureCatalogue::~FurnitureCatalogue() = default;
FurnitureCatalogue::FurnitureCatalogue(FurnitureCatalogue&&) noexcept = default;
FurnitureCatalogue& FurnitureCatalogue::operator=(FurnitureCatalogue&&) noexcept = default;

FurnitureCatalogue FurnitureCatalogue::Load(const std::vector<std::filesystem::path>& files,
                                            int max_texture_size) {
  if (max_texture_size < 1) {
    throw Error("furniture catalogue: max_texture_size must be at least 1, got " +
                std::to_string(max_texture_size));
  }
  std::vector<std::filesystem::path> sorted = files;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());

  FurnitureCatalogue catalogue;
  catalogue.max_texture_size_ = max_texture_size;
  for (const std::filesystem::path& path : sorted) {
    auto archive = std::make_unique<Archive>();
    archive->Open(path);
    const std::optional<std::string> text = archive->Read(kPropertiesName);
    if (!text) {
      throw Error(path.string() + ": not a furniture catalogue: it has no " +
                  std::string(kPropertiesName));
    }
    std::vector<CatalogueEntry> entries = ReadEntries(ParseProperties(*text), path);
    const int archive_index = static_cast<int>(catalogue.archives_.size());
    catalogue.archives_.push_back(std::move(archive));
    for (CatalogueEntry& e : entries) {
      catalogue.entries_.push_back(std::move(e));
      catalogue.entry_archive_.push_back(archive_index);
    }
  }
  catalogue.meshes_.resize(catalogue.entries_.size());
  return catalogue;
}

std::vector<std::filesystem::path> FurnitureCatalogue::DefaultFiles() {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  if (!std::filesystem::is_directory(kDefaultFolder, ec)) return files;
  for (std::filesystem::directory_iterator it(kDefaultFolder, ec), end; !ec && it != end;
       it.increment(ec)) {
    if (Lower(it->path().extension().string()) == ".sh3f" && it->is_regular_file(ec)) {
      files.push_back(it->path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<int> FurnitureCatalogue::WithLabel(uint8_t label) const {
  std::vector<int> out;
  for (size_t i = 0; i < entries_.size(); ++i) {
    if (entries_[i].label == label) out.push_back(static_cast<int>(i));
  }
  return out;
}

std::vector<int> FurnitureCatalogue::InCategory(const std::string& category) const {
  std::vector<int> out;
  for (size_t i = 0; i < entries_.size(); ++i) {
    if (entries_[i].category == category) out.push_back(static_cast<int>(i));
  }
  return out;
}

const ModelMesh& FurnitureCatalogue::Mesh(int index) const {
  EL_CHECK_GE(index, 0);
  EL_CHECK_LT(static_cast<size_t>(index), entries_.size());
  {
    std::lock_guard<std::mutex> lock(*mutex_);
    if (meshes_[index]) return *meshes_[index];
  }
  // Built outside the lock so that other models load meanwhile; archive reads lock the archive.
  auto mesh = std::make_unique<ModelMesh>(
      BuildMesh(*archives_[entry_archive_[index]], entries_[index], max_texture_size_));
  std::lock_guard<std::mutex> lock(*mutex_);
  if (!meshes_[index]) meshes_[index] = std::move(mesh);
  return *meshes_[index];
}

}  // namespace eyelevel
