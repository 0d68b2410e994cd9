# Google Benchmark programs, one file per stage, linked into one runner.
add_executable(eyelevel_bench render_bench.cc image_bench.cc synth_bench.cc ldi_bench.cc
               guided_bench.cc depth_bench.cc export_bench.cc)
target_link_libraries(eyelevel_bench PRIVATE eyelevel_depth eyelevel_export eyelevel_render eyelevel_ldi eyelevel_inpaint_learned eyelevel_synth eyelevel_metrics
                      benchmark::benchmark benchmark::benchmark_main eyelevel_warnings)
target_include_directories(eyelevel_bench PRIVATE ${PROJECT_SOURCE_DIR})
