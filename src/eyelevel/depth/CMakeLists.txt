# Depth: the network estimator (through nn/'s torch-free depth_inference.h), metric scale and
# level: the floor-plane fit (camera height, pitch and roll from radial depth and labels), equirect
# rotation for levelling, the Photo Sphere XMP pose (exiv2), and Google VR photo stereo JPEGs
# (vr_photo: extended XMP, its MD5 from OpenSSL's libcrypto).
find_package(PkgConfig REQUIRED)
# exiv2 0.27's headers live in /usr/include and come in through an IMPORTED target, so they are
# system headers: their warnings do not break the project's -Werror build.
pkg_check_modules(EXIV2 REQUIRED IMPORTED_TARGET exiv2)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)

eyelevel_module(depth
  SOURCES boundary_snap.cc estimator.cc floor_fit.cc level.cc pano_pose.cc vr_photo.cc
  DEPS eyelevel_geometry eyelevel_image eyelevel_nn PkgConfig::EXIV2 OpenSSL::Crypto
  TESTS boundary_snap_test.cc estimator_test.cc floor_fit_test.cc level_test.cc pano_pose_test.cc
        vr_photo_test.cc
  TEST_DEPS eyelevel_synth eyelevel_metrics nlohmann_json::nlohmann_json)
