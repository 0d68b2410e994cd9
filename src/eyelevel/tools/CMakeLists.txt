add_executable(eyelevel eyelevel.cc adapt_command.cc compare_command.cc estimate_command.cc
               synth_command.cc eval_command.cc
               ldi_command.cc train_command.cc export_command.cc serve_command.cc parse.cc
               batch_args.cc)
target_link_libraries(eyelevel PRIVATE eyelevel_pipeline eyelevel_serve eyelevel_synth eyelevel_nn CLI11::CLI11 opencv_core eyelevel_warnings)
target_include_directories(eyelevel PRIVATE ${PROJECT_SOURCE_DIR}/src)

if(EYELEVEL_BUILD_TESTS)
  # End-to-end tests of the binary: real files in, exit codes and messages out.
  add_executable(eyelevel_cli_tests cli_test.cc cli_hardening_test.cc batch_cli_test.cc
                 cubemap_cli_test.cc)
  target_link_libraries(eyelevel_cli_tests PRIVATE eyelevel_pipeline eyelevel_synth GTest::gtest
                        GTest::gtest_main eyelevel_warnings)
  target_compile_definitions(eyelevel_cli_tests PRIVATE EYELEVEL_BINARY="$<TARGET_FILE:eyelevel>")
  add_dependencies(eyelevel_cli_tests eyelevel)
  gtest_discover_tests(eyelevel_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cli)
endif()
