include(Catch)
# One Catch2 executable per area; each area's folder holds one test file per source file.
add_library(hgp_catch_main OBJECT catch_main.cpp)
target_link_libraries(hgp_catch_main PUBLIC Catch2::Catch2)

foreach(area common support lib c_api trainer sim daemon docs)
  add_subdirectory(${area})
endforeach()
# Installing and building against the install is the release build's test: an instrumented
# libhgp.so cannot be loaded by the uninstrumented examples.
if(NOT HGP_SANITIZE)
  add_subdirectory(packaging)
endif()
option(HGP_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; see scripts/fuzz.sh)" OFF)
if(HGP_FUZZ)
  add_subdirectory(fuzz)
endif()
option(HGP_BUILD_BENCH "Build hgp-bench (benchmarks; not a test)" ON)
if(HGP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
