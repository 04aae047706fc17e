include(Catch)
# One Catch2 executable per area; each area's folder holds one test file per source file.
add_library(hgp_catch_main OBJECT catch_main.cpp)
target_link_libraries(hgp_catch_main PUBLIC Catch2::Catch2)
# Catch2's implementation is not code under test: in the sanitizer build it is compiled without
# the sanitizers and linked into the instrumented test executables like any uninstrumented library.
get_target_property(HGP_CATCH_MAIN_OPTIONS hgp_catch_main COMPILE_OPTIONS)
list(REMOVE_ITEM HGP_CATCH_MAIN_OPTIONS ${HGP_SANITIZE_FLAGS})
set_target_properties(hgp_catch_main PROPERTIES COMPILE_OPTIONS "${HGP_CATCH_MAIN_OPTIONS}")

foreach(area common support lib c_api trainer sim daemon)
  add_subdirectory(${area})
endforeach()
# The release build's checks: installing and building against the install (an instrumented
# libhgp.so cannot be loaded by the uninstrumented examples), and the program reference
# (every program, hgp-bench among them, which the sanitizer build leaves out).
if(NOT HGP_SANITIZE)
  add_subdirectory(packaging)
  add_subdirectory(docs)
endif()
option(HGP_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; see scripts/fuzz.sh)" OFF)
if(HGP_FUZZ)
  add_subdirectory(fuzz)
endif()
option(HGP_BUILD_BENCH "Build hgp-bench (benchmarks; not a test)" ON)
if(HGP_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The test files build for speed. The code under test keeps the build's flags (it is compiled
# into the libraries above); the test files themselves compile at -O1 and share one precompiled
# header per executable with Catch2, Eigen and the standard headers most of them include, since
# parsing those was half of each test file's compile time. -O1 changes no floating-point result:
# without -ffast-math GCC neither reassociates nor contracts at any level (test_lib also sets
# -ffp-contract=off).
# Catch2's runner (catch_main.cpp, the whole of Catch2's implementation) is test code too: -O1.
target_compile_options(hgp_catch_main PRIVATE $<$<CONFIG:Release>:-O1>)
foreach(target test_lib test_trainer test_daemon test_sim test_support)
  target_precompile_headers(${target} PRIVATE <catch2/catch.hpp> <algorithm> <cmath> <cstring> <random>
                            <string> <vector>)
  target_compile_options(${target} PRIVATE $<$<CONFIG:Release>:-O1>)
endforeach()
foreach(target test_lib test_trainer test_daemon test_sim)  # test_support has no Eigen
  target_precompile_headers(${target} PRIVATE <Eigen/Dense>)
endforeach()
