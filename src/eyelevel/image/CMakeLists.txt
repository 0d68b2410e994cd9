# Image: Image<T>, I/O (colour, depth, labels), strict decoding (libpng, libjpeg; the header of
# every format read before its pixels), resampling, depth edges and the edge-aware upsampler.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMAGE_CODECS REQUIRED IMPORTED_TARGET libpng libjpeg libtiff-4 libwebp)

eyelevel_module(image
  SOURCES io.cc decode.cc resample.cc depth_edges.cc fast_marching_fill.cc guided_upsample.cc
          visualize.cc
  DEPS eyelevel_geometry opencv_core opencv_imgproc opencv_imgcodecs PkgConfig::IMAGE_CODECS
  TESTS io_test.cc decode_test.cc resample_test.cc fast_marching_fill_test.cc
        guided_upsample_test.cc visualize_test.cc)
