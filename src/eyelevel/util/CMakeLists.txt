eyelevel_module(util
  SOURCES error.cc fs.cc huge_page_allocator.cc log.cc memory.cc limits.cc progress.cc temp_files.cc threads.cc
          timer.cc
  DEPS spdlog::spdlog fmt::fmt Threads::Threads
  TESTS fast_math_test.cc fs_test.cc threads_test.cc)
