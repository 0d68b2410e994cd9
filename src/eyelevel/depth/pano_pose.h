// Google Photo Sphere XMP (GPano namespace) of a panorama file: its projection and the camera pose
// the capture device recorded, read with exiv2 (JPEG, PNG, WebP, TIFF and the other formats exiv2
// knows); and the metadata EyeLevel writes on the panoramas it makes. The exiv2 headers stay in
// pano_pose.cc.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace eyelevel {

// The GPano properties EyeLevel uses. Angles are in degrees with the GPano conventions, which are
// those of depth/level.h for pitch and roll.
struct PanoPose {
  std::string projection_type;  // GPano:ProjectionType, e.g. "equirectangular"; "" when absent.
  // GPano:PoseHeadingDegrees: compass heading of the image centre, in [0, 360).
  std::optional<double> heading_deg;
  // GPano:PosePitchDegrees: elevation of the image centre above the horizon, in [-90, 90].
  std::optional<double> pitch_deg;
  // GPano:PoseRollDegrees: in [-180, 180]; > 0 = the horizon turns counterclockwise in the image.
  std::optional<double> roll_deg;

  // True when the file records a pitch or a roll (a missing one counts as 0).
  bool HasTilt() const { return pitch_deg.has_value() || roll_deg.has_value(); }

  // LevelFromCamera(pitch, roll) (depth/level.h), missing angles as 0: levels the panorama
  // with RotateEquirect*; the heading is not applied.
  Eigen::Matrix3d LevelingRotation() const;
};

// Reads the GPano properties of `path`. Returns nullopt when the file has no XMP or its XMP has
// none of ProjectionType / PoseHeadingDegrees / PosePitchDegrees / PoseRollDegrees. Throws Error
// naming the file when it is missing or unreadable, its format is unknown to exiv2, or an angle is
// not a number or out of its range. Thread-safe; exiv2's own warnings are muted.
std::optional<PanoPose> ReadPanoPose(const std::filesystem::path& path);

// The XMP namespace of EyeLevel's own properties (prefix "eyelevel").
inline constexpr const char* kEyeLevelXmpNamespace = "https://eyelevel.invalid/ns/xmp/1.0/";

// The Google image namespace (prefix "GImage") of VR photos (depth/vr_photo.h), registered with
// exiv2 here, with xmpNote (http://ns.adobe.com/xmp/note/), so that "Xmp.GImage.*" and
// "Xmp.xmpNote.*" keys work in PanoOutputMetadata::extra_xmp and DecodeXmpPacket.
inline constexpr const char* kGImageXmpNamespace = "http://ns.google.com/photos/1.0/image/";

// PanoOutputMetadata::stereo_layout of a Google VR photo (depth/vr_photo.h): the file is the left
// eye's equirect, with GPano, and carries the right eye in its extended XMP.
inline constexpr const char* kVrPhotoStereoLayout = "vr-photo";

// What EyeLevel records in an equirect panorama it writes (WritePanoMetadata).
struct PanoOutputMetadata {
  int width = 0;   // The output's size: GPano full panorama = cropped area, at offset 0, 0.
  int height = 0;  //
  // The capture's GPano pose, carried over: outputs are in the capture's frame (adapt levels,
  // shifts and un-levels), so its heading, pitch and roll still hold.
  std::optional<PanoPose> pose;
  std::optional<double> capture_height_m;  // eyelevel:CaptureHeightMeters, when known.
  std::optional<double> eye_height_m;      // eyelevel:EyeHeightMeters, when known.
  double shift_m = 0.0;                    // eyelevel:EyeShiftMeters (positive = up).
  std::string method;                      // eyelevel:Method, e.g. "ldi (learned)".
  // Packed omnidirectional stereo, eyelevel:StereoLayout ("top-bottom" or "side-by-side", left
  // eye first; empty = mono) with eyelevel:InterpupillaryDistanceMillimeters. Such a file gets no
  // GPano: GPano describes one equirect image, so a Photo Sphere viewer would wrap both eyes
  // around one sphere; stereo players go by the layout instead. The exception is
  // kVrPhotoStereoLayout ("vr-photo"): the file is then the left eye alone and gets GPano.
  std::string stereo_layout;
  double ipd_m = 0.0;
  // A cubemap, eyelevel:CubemapLayout ("c3x2" or "faces"; empty = equirect) and, for one face
  // of six files, eyelevel:CubeFace (r l u d f b). No GPano either: it describes equirects only.
  std::string cubemap_layout;
  std::string cube_face;
  // Further XMP text properties, as exiv2 keys and values ({"Xmp.GImage.Mime", "image/jpeg"}),
  // written last; their namespaces must be known to exiv2 (xmpNote, GImage and the usual ones).
  std::vector<std::pair<std::string, std::string>> extra_xmp;
  // Input whose EXIF and ICC profile are carried over (empty: none). EXIF pixel dimensions are
  // set to the output's and the EXIF thumbnail is dropped (it shows the input).
  std::filesystem::path source;
};

// What a panorama EyeLevel wrote says of how it was made (the eyelevel: properties above).
struct EyeLevelRecord {
  std::optional<double> shift_m;  // eyelevel:EyeShiftMeters.
  std::string method;             // eyelevel:Method ("" when absent).
  std::string stereo_layout;      // eyelevel:StereoLayout ("" = mono).
  std::optional<double> ipd_m;    // eyelevel:InterpupillaryDistanceMillimeters / 1000.
  std::string cubemap_layout;     // eyelevel:CubemapLayout ("" = equirect).
};

// Reads the EyeLevelRecord of `path`; nullopt when it has no eyelevel:EyeShiftMeters, or it is
// not a file exiv2 can read (an EXR, a damaged file). Never throws Error for the file's content:
// it decides whether a batch output is already done. Thread-safe.
std::optional<EyeLevelRecord> ReadEyeLevelRecord(const std::filesystem::path& path);

// Writes Photo Sphere XMP (GPano:ProjectionType equirectangular, UsePanoramaViewer, the full and
// cropped sizes, the pose when known; none for packed stereo, VR photos excepted, or a cubemap; the
// eyelevel: properties above; then meta.extra_xmp) into the JPEG, PNG, WebP or TIFF `path`, in
// place, and carries the EXIF and ICC profile of `meta.source` over. Metadata that a source holds
// but exiv2 cannot read is left out (logged at debug level), never an error. Throws Error when
// `path` is not one of those formats or cannot be rewritten. Thread-safe.
void WritePanoMetadata(const std::filesystem::path& path, const PanoOutputMetadata& meta);

// The properties of one serialized XMP packet (an x:xmpmeta or rdf:RDF element, with or without
// the xpacket wrapper, as a JPEG APP1 segment holds it), as exiv2 keys
// ("Xmp.xmpNote.HasExtendedXMP") and their text. Throws Error, starting with `what` (the file
// and which packet), when exiv2 cannot parse it. Thread-safe.
std::map<std::string, std::string> DecodeXmpPacket(const std::string& packet,
                                                   const std::string& what);

}  // namespace eyelevel
