// Google "VR photo" JPEGs (the Cardboard Camera format): an omnidirectional stereo panorama in
// one file. The primary image is the left eye's equirect with Photo Sphere XMP (GPano) and
// GImage:Mime; the right eye's encoded image is base64 text in GImage:Data of the EXTENDED XMP
// (Adobe XMP Specification Part 3, 1.1.3.1: APP1 segments "http://ns.adobe.com/xmp/extension/"
// that the main XMP's xmpNote:HasExtendedXMP names by the MD5 of the extended packet), since it
// does not fit one 64 KB segment. exiv2 0.27 writes neither, so the segments are spliced in here.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include "eyelevel/depth/pano_pose.h"
#include "eyelevel/image/image.h"

namespace eyelevel {

// Writes `left` and `right` (sRGB RGB floats in [0,1], values clamped; the same size, 2:1) as a
// VR photo JPEG at `path`, both eyes encoded with `jpeg_quality` (1-100). The main XMP gets what
// WritePanoMetadata writes for `meta` (EXIF and ICC of meta.source, the pose, the eyelevel:
// properties) with GPano for the left eye's equirect, plus GImage:Mime "image/jpeg" and
// xmpNote:HasExtendedXMP; meta.width, meta.height and meta.stereo_layout are overridden (the
// left eye's size, kVrPhotoStereoLayout) and meta.cubemap_layout must be empty. The file appears
// atomically (WriteAtomically); nothing is left behind on failure. Throws Error when the extension
// is not .jpg/.jpeg, the quality is out of range, the eyes are empty, differ in size or are not
// 2:1, or the file cannot be written. Thread-safe.
void WriteVrPhotoJpeg(const std::filesystem::path& path, const ImageF& left, const ImageF& right,
                      int jpeg_quality, const PanoOutputMetadata& meta);

// Both eyes of a VR photo and what its XMP said of them.
struct VrPhoto {
  ImageF left;              // The primary image, sRGB RGB in [0,1].
  ImageF right;             // Decoded from GImage:Data, sRGB RGB in [0,1]; the same size as `left`.
  std::string gimage_mime;  // GImage:Mime of the main XMP, e.g. "image/jpeg".
  std::string extended_xmp_guid;  // xmpNote:HasExtendedXMP: the extended packet's MD5, hex.
  size_t extended_xmp_bytes = 0;  // Size of the reassembled extended XMP packet.
  int extended_xmp_segments = 0;  // APP1 segments it was split into.
};

// Reads a VR photo JPEG: the primary image as the left eye; the extended XMP reassembled from the
// APP1 segments whose GUID is the main XMP's xmpNote:HasExtendedXMP (others are ignored, as the
// XMP specification says), checked to tile its full length exactly and to have that MD5; and the
// right eye decoded from its base64 GImage:Data. Throws Error with one line naming the file on
// any malformed input: not a JPEG, a segment cut short, no XMP or no extended XMP, missing,
// overlapping or inconsistent chunks, an MD5 mismatch, no GImage:Data, bad base64, an
// undecodable right eye or one whose size differs from the left's. Thread-safe.
VrPhoto ReadVrPhotoJpeg(const std::filesystem::path& path);

}  // namespace eyelevel
