cmake_minimum_required(VERSION 3.18)
project(hgp VERSION 0.2.0 LANGUAGES C CXX)

# Release with -O3 unless the user asks otherwise.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_C_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_C_STANDARD 11)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(HGP_NATIVE "Compile with -march=native (benchmarks print which build they ran)" OFF)
option(HGP_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HGP_BUILD_TESTS "Build the Catch2 test suite" ON)
option(HGP_UNITY_BUILD "Unity-build every target outside lib/ (scripts/test.sh's sanitizer tree)" OFF)
option(HGP_RELATIVE_FILE_NAMES "Name source files from the repository's root in __FILE__ and debug info (scripts/compiler_cache.sh)" OFF)

if(HGP_NATIVE)
  add_compile_options(-march=native)
endif()
set(HGP_SANITIZE_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
if(HGP_SANITIZE)
  add_compile_options(${HGP_SANITIZE_FLAGS})
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra)
if(HGP_RELATIVE_FILE_NAMES)
  add_compile_options(-ffile-prefix-map=${PROJECT_SOURCE_DIR}/=)
endif()

# Every program lands in build/bin.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# A string baked into programs so benchmarks can say which build they ran.
set(HGP_BUILD_DESCRIPTION "${CMAKE_BUILD_TYPE} ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} native=${HGP_NATIVE} sanitize=${HGP_SANITIZE}")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(mujoco REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_program(LCM_GEN lcm-gen REQUIRED)
find_path(LIBSVM_INCLUDE_DIR libsvm/svm.h REQUIRED)
find_library(LIBSVM_LIBRARY svm REQUIRED)
add_library(libsvm::svm UNKNOWN IMPORTED)
set_target_properties(libsvm::svm PROPERTIES IMPORTED_LOCATION ${LIBSVM_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${LIBSVM_INCLUDE_DIR})
find_program(HGP_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)

include(GNUInstallDirs)

add_subdirectory(support)
add_subdirectory(lib)
# Everything after the runtime may be compiled a few files to a translation unit (fewer copies
# of the same Eigen and standard-library code to compile). The runtime never is: its inlining
# is part of its measured speed, and its kernels are compiled once per instruction set.
set(CMAKE_UNITY_BUILD ${HGP_UNITY_BUILD})
add_subdirectory(lcm_types)
add_subdirectory(offline_trainer)
add_subdirectory(sim)
add_subdirectory(daemon)
if(HGP_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
  add_subdirectory(tests)
endif()
add_subdirectory(packaging)  # last: it installs targets of every folder above
