eyelevel_module(render
  SOURCES sphere_rasterizer.cc parallax.cc ldi_render.cc stereo_render.cc
  DEPS eyelevel_image eyelevel_ldi
  TESTS sphere_rasterizer_test.cc parallax_test.cc ldi_render_test.cc stereo_render_test.cc
  TEST_DEPS eyelevel_synth eyelevel_metrics)
