eyelevel_module(metrics
  SOURCES image_metrics.cc flip.cc depth_metrics.cc depth_compare.cc edge_metrics.cc
  DEPS eyelevel_image
  TESTS image_metrics_test.cc flip_test.cc depth_metrics_test.cc depth_compare_test.cc
        edge_metrics_test.cc)
