eyelevel_module(pipeline
  SOURCES adapt.cc batch.cc compare.cc methods.cc eval.cc eval_external.cc ldi_pipeline.cc
  DEPS eyelevel_depth eyelevel_render eyelevel_export eyelevel_ldi eyelevel_inpaint_learned eyelevel_metrics eyelevel_synth nlohmann_json::nlohmann_json
  TESTS adapt_test.cc compare_test.cc eval_test.cc eval_external_test.cc ldi_pipeline_test.cc
    stereo_pipeline_test.cc batch_test.cc formats_test.cc
  TEST_DEPS eyelevel_synth)
