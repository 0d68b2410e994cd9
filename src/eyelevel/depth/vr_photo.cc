#include "eyelevel/depth/vr_photo.h"

#include <fmt/format.h>
#include <openssl/evp.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include "eyelevel/image/io.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/temp_files.h"

namespace eyelevel {
namespace fs = std::filesystem;

namespace {

// JPEG markers (ITU T.81, B.1.1.3).
constexpr unsigned char kSoi = 0xD8;
constexpr unsigned char kEoi = 0xD9;
constexpr unsigned char kSos = 0xDA;
constexpr unsigned char kApp1 = 0xE1;

// Signatures that open the payload of an APP1 segment: the main XMP packet and an extended XMP
// chunk (XMP Specification Part 3, 1.1.3), each with its terminating NUL.
constexpr std::string_view kXmpSignature{"http://ns.adobe.com/xap/1.0/\0", 29};
constexpr std::string_view kExtensionSignature{"http://ns.adobe.com/xmp/extension/\0", 35};
constexpr size_t kGuidChars = 32;  // The MD5 digest as uppercase hex.
// Signature, GUID, full length and offset of the chunk (4 bytes big-endian each).
constexpr size_t kExtensionHeaderBytes = kExtensionSignature.size() + kGuidChars + 4 + 4;
// A segment's length field counts itself and is 16 bits, so a chunk holds at most this much.
constexpr size_t kMaxSegmentLength = 65535;
constexpr size_t kMaxChunkBytes = kMaxSegmentLength - 2 - kExtensionHeaderBytes;

// One marker segment before the image data.
struct Segment {
  unsigned char marker = 0;
  size_t start = 0;    // Offset of its 0xFF.
  size_t payload = 0;  // Offset of what follows the length field.
  size_t size = 0;     // Payload bytes (the length field minus 2).
  size_t end() const { return payload + size; }
};

std::string ReadFileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open the file");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(path.string() + ": cannot read the file");
  return bytes;
}

void WriteFileBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw Error(path.string() + ": cannot write the file");
}

unsigned char Byte(const std::string& bytes, size_t i) {
  return static_cast<unsigned char>(bytes[i]);
}

uint32_t BigEndian32(const std::string& bytes, size_t i) {
  uint32_t value = 0;
  for (size_t k = 0; k < 4; ++k) value = (value << 8) | Byte(bytes, i + k);
  return value;
}

void AppendBigEndian(std::string* out, uint32_t value, int bytes) {
  for (int i = bytes - 1; i >= 0; --i) out->push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
}

// The marker segments of a JPEG from SOI up to and including SOS (whose payload is its header
// only). Throws Error, naming `what`, when the structure is broken or cut short.
std::vector<Segment> ParseJpegSegments(const std::string& bytes, const std::string& what) {
  if (bytes.size() < 2 || Byte(bytes, 0) != 0xFF || Byte(bytes, 1) != kSoi) {
    throw Error(what + ": not a JPEG file (no SOI marker)");
  }
  std::vector<Segment> segments;
  size_t pos = 2;
  while (true) {
    if (pos >= bytes.size()) throw Error(what + ": the JPEG file ends before its image data");
    if (Byte(bytes, pos) != 0xFF) {
      throw Error(fmt::format("{}: broken JPEG structure: no marker at byte {}", what, pos));
    }
    Segment segment;
    segment.start = pos;
    while (pos < bytes.size() && Byte(bytes, pos) == 0xFF) ++pos;  // Fill bytes.
    if (pos >= bytes.size()) throw Error(what + ": the JPEG file ends before its image data");
    segment.marker = Byte(bytes, pos++);
    if (segment.marker == kEoi) throw Error(what + ": the JPEG file has no image data");
    if (segment.marker == 0x00 || segment.marker == kSoi) {
      throw Error(fmt::format("{}: broken JPEG structure: marker 0x{:02X} at byte {}", what,
                              segment.marker, segment.start));
    }
    if (segment.marker == 0x01 || (segment.marker >= 0xD0 && segment.marker <= 0xD7)) {
      continue;  // TEM and RSTn stand alone.
    }
    if (pos + 2 > bytes.size()) throw Error(what + ": the JPEG file is cut short");
    const size_t length = (static_cast<size_t>(Byte(bytes, pos)) << 8) | Byte(bytes, pos + 1);
    if (length < 2) {
      throw Error(fmt::format("{}: broken JPEG structure: segment length {} at byte {}", what,
                              length, segment.start));
    }
    segment.payload = pos + 2;
    segment.size = length - 2;
    if (segment.end() > bytes.size()) {
      throw Error(fmt::format("{}: the JPEG file is cut short (in the segment at byte {})", what,
                              segment.start));
    }
    segments.push_back(segment);
    if (segment.marker == kSos) return segments;
    pos = segment.end();
  }
}

bool StartsWith(const std::string& bytes, const Segment& segment, std::string_view prefix) {
  return segment.marker == kApp1 && segment.size >= prefix.size() &&
         std::string_view(bytes).substr(segment.payload, prefix.size()) == prefix;
}

// The MD5 digest of `data` as 32 uppercase hex digits (OpenSSL).
std::string Md5Hex(std::string_view data) {
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int digest_size = 0;
  if (EVP_Digest(data.data(), data.size(), digest.data(), &digest_size, EVP_md5(), nullptr) != 1 ||
      digest_size != 16) {
    throw Error("cannot compute an MD5 digest (OpenSSL's EVP_Digest failed)");
  }
  std::string hex;
  for (unsigned int i = 0; i < digest_size; ++i) hex += fmt::format("{:02X}", digest[i]);
  return hex;
}

constexpr std::string_view kBase64Alphabet =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

// RFC 4648 base64 with padding, no line breaks.
std::string Base64Encode(const std::string& bytes) {
  std::string text;
  text.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t n = std::min<size_t>(3, bytes.size() - i);
    uint32_t group = static_cast<uint32_t>(Byte(bytes, i)) << 16;
    if (n > 1) group |= static_cast<uint32_t>(Byte(bytes, i + 1)) << 8;
    if (n > 2) group |= Byte(bytes, i + 2);
    for (size_t k = 0; k < 4; ++k) {
      text.push_back(k <= n ? kBase64Alphabet[(group >> (18 - 6 * k)) & 0x3F] : '=');
    }
  }
  return text;
}

// Decodes RFC 4648 base64, skipping white space (XML may wrap it); the padding may be left out.
// Throws Error, naming `what`, on any other character, misplaced padding or a dangling digit.
std::string Base64Decode(std::string_view text, const std::string& what) {
  std::array<int, 256> value{};
  value.fill(-1);
  for (size_t i = 0; i < kBase64Alphabet.size(); ++i) {
    value[static_cast<unsigned char>(kBase64Alphabet[i])] = static_cast<int>(i);
  }
  std::string bytes;
  bytes.reserve(text.size() / 4 * 3);
  uint32_t group = 0;
  int digits = 0;   // In `group`.
  int padding = 0;  // '=' seen; only white space and '=' may follow.
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n') continue;
    if (c == '=' && digits >= 2 && digits + padding < 4) {
      ++padding;
      continue;
    }
    if (value[c] < 0 || padding > 0) {
      throw Error(fmt::format("{} is not base64 (character 0x{:02X} at {})", what, c, i));
    }
    group = (group << 6) | static_cast<uint32_t>(value[c]);
    if (++digits == 4) {
      for (int k = 2; k >= 0; --k) bytes.push_back(static_cast<char>((group >> (8 * k)) & 0xFF));
      group = 0;
      digits = 0;
    }
  }
  if (digits == 1) throw Error(what + " is not base64 (its length is wrong)");
  if (digits > 0) {  // 2 or 3 digits left: 1 or 2 bytes.
    group <<= 6 * (4 - digits);
    for (int k = 2; k > 3 - digits; --k) {
      bytes.push_back(static_cast<char>((group >> (8 * k)) & 0xFF));
    }
  }
  return bytes;
}

// The extended XMP packet of a VR photo: the right eye's image in GImage:Data. Serialised without
// a packet wrapper (XMP Specification Part 3, 1.1.3.1).
std::string ExtendedXmpPacket(const std::string& right_jpeg) {
  return std::string(
             "<x:xmpmeta xmlns:x=\"adobe:ns:meta/\">"
             "<rdf:RDF xmlns:rdf=\"http://www.w3.org/1999/02/22-rdf-syntax-ns#\">"
             "<rdf:Description rdf:about=\"\" xmlns:GImage=\"") +
         kGImageXmpNamespace + "\" GImage:Data=\"" + Base64Encode(right_jpeg) +
         "\"/></rdf:RDF></x:xmpmeta>";
}

// `jpeg` with `extended` spliced in after its main XMP segment as extended XMP APP1 segments
// named `guid`; extended XMP segments it already had are dropped.
std::string InsertExtendedXmp(const std::string& jpeg, const std::string& extended,
                              const std::string& guid, const std::string& what) {
  if (extended.size() > std::numeric_limits<uint32_t>::max()) {
    throw Error(what + ": the right eye is too large for extended XMP (over 4 GiB as base64)");
  }
  const std::vector<Segment> segments = ParseJpegSegments(jpeg, what);
  const auto xmp = std::find_if(segments.begin(), segments.end(), [&](const Segment& s) {
    return StartsWith(jpeg, s, kXmpSignature);
  });
  EL_CHECK(xmp != segments.end());  // WritePanoMetadata always writes XMP.
  std::string out;
  out.reserve(jpeg.size() + extended.size() +
              (extended.size() / kMaxChunkBytes + 1) * (4 + kExtensionHeaderBytes));
  size_t copied = 0;  // Bytes of `jpeg` already in `out`, or skipped.
  for (const Segment& segment : segments) {
    if (StartsWith(jpeg, segment, kExtensionSignature)) {
      out.append(jpeg, copied, segment.start - copied);
      copied = segment.end();
    }
    if (segment.start != xmp->start) continue;
    out.append(jpeg, copied, segment.end() - copied);
    copied = segment.end();
    const auto full = static_cast<uint32_t>(extended.size());
    for (size_t offset = 0; offset < extended.size(); offset += kMaxChunkBytes) {
      const size_t chunk = std::min(kMaxChunkBytes, extended.size() - offset);
      out.push_back(static_cast<char>(0xFF));
      out.push_back(static_cast<char>(kApp1));
      AppendBigEndian(&out, static_cast<uint32_t>(2 + kExtensionHeaderBytes + chunk), 2);
      out.append(kExtensionSignature);
      out.append(guid);
      AppendBigEndian(&out, full, 4);
      AppendBigEndian(&out, static_cast<uint32_t>(offset), 4);
      out.append(extended, offset, chunk);
    }
  }
  out.append(jpeg, copied, std::string::npos);
  return out;
}

std::string Trimmed(const std::string& text) {
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  return text.substr(first, text.find_last_not_of(" \t\r\n") - first + 1);
}

std::string Upper(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return text;
}

// One extended XMP chunk of the GUID sought.
struct Chunk {
  uint32_t offset = 0;
  size_t payload = 0;  // Where its bytes start in the file.
  size_t size = 0;
};

// The extended XMP packet named `guid`, reassembled from the APP1 segments of `file` and checked
// (lengths, offsets and MD5); *segment_count receives how many it came in.
std::string ReassembleExtendedXmp(const std::string& file, const std::vector<Segment>& segments,
                                  const std::string& guid, const std::string& what,
                                  int* segment_count) {
  std::vector<Chunk> chunks;
  std::optional<uint32_t> full_length;
  for (const Segment& segment : segments) {
    if (!StartsWith(file, segment, kExtensionSignature)) continue;
    if (segment.size < kExtensionHeaderBytes) {
      throw Error(
          fmt::format("{}: the extended XMP segment at byte {} is too short", what, segment.start));
    }
    const size_t header = segment.payload + kExtensionSignature.size();
    // Chunks of another GUID belong to stale extended XMP: the specification says to ignore them.
    if (Upper(file.substr(header, kGuidChars)) != guid) continue;
    const uint32_t full = BigEndian32(file, header + kGuidChars);
    Chunk chunk{BigEndian32(file, header + kGuidChars + 4), segment.payload + kExtensionHeaderBytes,
                segment.size - kExtensionHeaderBytes};
    if (full_length && *full_length != full) {
      throw Error(
          fmt::format("{}: the extended XMP segments disagree on its length ({} and {} bytes)",
                      what, *full_length, full));
    }
    full_length = full;
    if (chunk.offset + uint64_t{chunk.size} > full) {
      throw Error(fmt::format(
          "{}: the extended XMP chunk at offset {} ({} bytes) overruns its length of {} bytes",
          what, chunk.offset, chunk.size, full));
    }
    chunks.push_back(chunk);
  }
  if (chunks.empty()) {
    throw Error(what + ": no extended XMP segment has the GUID " + guid +
                " that its xmpNote:HasExtendedXMP names");
  }
  // The chunks must tile [0, full length) exactly.
  std::stable_sort(chunks.begin(), chunks.end(),
                   [](const Chunk& a, const Chunk& b) { return a.offset < b.offset; });
  uint64_t covered = 0;
  for (const Chunk& chunk : chunks) {
    if (chunk.offset != covered) {
      throw Error(fmt::format("{}: the extended XMP chunks {} at byte {} of {}", what,
                              chunk.offset < covered ? "overlap" : "leave a gap", covered,
                              *full_length));
    }
    covered += chunk.size;
  }
  if (covered != *full_length) {
    throw Error(fmt::format("{}: the extended XMP is incomplete: {} of its {} bytes are present",
                            what, covered, *full_length));
  }
  std::string packet;
  packet.reserve(*full_length);
  for (const Chunk& chunk : chunks) packet.append(file, chunk.payload, chunk.size);
  const std::string md5 = Md5Hex(packet);
  if (md5 != guid) {
    throw Error(what + ": the extended XMP is corrupt: its MD5 is " + md5 + ", not its GUID " +
                guid);
  }
  *segment_count = static_cast<int>(chunks.size());
  return packet;
}

// Decodes an encoded image held in memory through a private temporary file, so that it gets the
// strict decoder of image/decode.h. Errors name `what` instead of the temporary file.
ImageF DecodeImageBytes(const std::string& bytes, const std::string& what) {
  const TempDir dir("eyelevel_vr_photo_");
  const ScopedTempPath registered_dir(dir.path(), /*is_folder=*/true);
  const fs::path file = dir / "image";
  const ScopedTempPath registered_file(file, /*is_folder=*/false);
  WriteFileBytes(file, bytes);
  try {
    return ConvertEncoding(ReadColor(file), ColorEncoding::kSrgb).rgb;
  } catch (const Error& e) {
    std::string message = e.what();
    const std::string prefix = file.string() + ": ";
    if (message.compare(0, prefix.size(), prefix) == 0) message.erase(0, prefix.size());
    throw Error(what + " cannot be decoded: " + message);
  }
}

}  // namespace

void WriteVrPhotoJpeg(const fs::path& path, const ImageF& left, const ImageF& right,
                      int jpeg_quality, const PanoOutputMetadata& meta) {
  const std::string ext = LowerExtension(path);
  if (ext != ".jpg" && ext != ".jpeg") {
    throw Error(path.string() + ": a VR photo is a JPEG file (use .jpg or .jpeg)");
  }
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    throw Error(
        fmt::format("{}: JPEG quality must be in [1, 100] (got {})", path.string(), jpeg_quality));
  }
  if (left.empty() || !left.SameShape(right) || left.width() != 2 * left.height()) {
    throw Error(
        fmt::format("{}: a VR photo needs two 2:1 equirects of the same size (got {}x{} and {}x{})",
                    path.string(), left.width(), left.height(), right.width(), right.height()));
  }
  EL_CHECK_EQ(left.channels(), 3);
  EL_CHECK(meta.cubemap_layout.empty());
  PanoOutputMetadata main = meta;
  main.width = left.width();
  main.height = left.height();
  main.stereo_layout = kVrPhotoStereoLayout;
  WriteAtomically(path, [&](const fs::path& temp) {
    // Encode the right eye into its extended XMP packet
    WriteColor(temp, {right, ColorEncoding::kSrgb}, /*sixteen_bit=*/false, jpeg_quality);
    const std::string extended = ExtendedXmpPacket(ReadFileBytes(temp));
    const std::string guid = Md5Hex(extended);
    // The left eye, with the main XMP naming the extended packet
    WriteColor(temp, {left, ColorEncoding::kSrgb}, /*sixteen_bit=*/false, jpeg_quality);
    main.extra_xmp.emplace_back("Xmp.GImage.Mime", "image/jpeg");
    main.extra_xmp.emplace_back("Xmp.xmpNote.HasExtendedXMP", guid);
    WritePanoMetadata(temp, main);
    // Splice the extended XMP segments in after the main XMP segment
    WriteFileBytes(temp, InsertExtendedXmp(ReadFileBytes(temp), extended, guid, path.string()));
  });
}

VrPhoto ReadVrPhotoJpeg(const fs::path& path) {
  CheckInputFile(path, "VR photo");
  const std::string what = path.string();
  const std::string file = ReadFileBytes(path);
  const std::vector<Segment> segments = ParseJpegSegments(file, what);

  // The main XMP: the GUID of the extended packet and the right eye's type
  const auto xmp = std::find_if(segments.begin(), segments.end(), [&](const Segment& s) {
    return StartsWith(file, s, kXmpSignature);
  });
  if (xmp == segments.end()) throw Error(what + ": not a VR photo: the JPEG has no XMP");
  const std::map<std::string, std::string> main = DecodeXmpPacket(
      file.substr(xmp->payload + kXmpSignature.size(), xmp->size - kXmpSignature.size()),
      what + ": its XMP");
  VrPhoto photo;
  const auto guid = main.find("Xmp.xmpNote.HasExtendedXMP");
  if (guid == main.end()) {
    throw Error(what + ": not a VR photo: its XMP has no xmpNote:HasExtendedXMP (no extended XMP)");
  }
  photo.extended_xmp_guid = Upper(Trimmed(guid->second));
  if (photo.extended_xmp_guid.size() != kGuidChars ||
      !std::all_of(photo.extended_xmp_guid.begin(), photo.extended_xmp_guid.end(),
                   [](unsigned char c) { return std::isxdigit(c) != 0; })) {
    throw Error(what + ": its xmpNote:HasExtendedXMP '" + guid->second +
                "' is not a 32-digit hex MD5 digest");
  }
  const auto mime = main.find("Xmp.GImage.Mime");
  if (mime == main.end()) throw Error(what + ": not a VR photo: its XMP has no GImage:Mime");
  photo.gimage_mime = Trimmed(mime->second);

  // The extended XMP: the right eye
  const std::string extended = ReassembleExtendedXmp(file, segments, photo.extended_xmp_guid, what,
                                                     &photo.extended_xmp_segments);
  photo.extended_xmp_bytes = extended.size();
  const std::map<std::string, std::string> more =
      DecodeXmpPacket(extended, what + ": its extended XMP");
  const auto data = more.find("Xmp.GImage.Data");
  if (data == more.end()) {
    throw Error(what + ": not a VR photo: its extended XMP has no GImage:Data");
  }
  photo.right = DecodeImageBytes(Base64Decode(data->second, what + ": its GImage:Data"),
                                 what + ": the right eye in GImage:Data");

  // The left eye
  photo.left = ReadColor(path).rgb;
  if (!photo.left.SameShape(photo.right)) {
    throw Error(fmt::format("{}: the right eye is {}x{}, the left eye {}x{}", what,
                            photo.right.width(), photo.right.height(), photo.left.width(),
                            photo.left.height()));
  }
  return photo;
}

}  // namespace eyelevel
