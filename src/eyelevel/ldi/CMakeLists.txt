eyelevel_module(ldi
  SOURCES discontinuities.cc ldi.cc builder.cc ldi_io.cc
  DEPS eyelevel_image eyelevel_inpaint nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs
  TESTS discontinuities_test.cc ldi_test.cc builder_test.cc ldi_io_test.cc
  TEST_DEPS eyelevel_synth eyelevel_metrics eyelevel_render)
