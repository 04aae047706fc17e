# hgp::runtime (libhgp): load a model, Algorithm 2 in fixed memory. Eigen only: no Ceres,
# libsvm or LCM headers here, no model writer, nothing that allocates after the workspace.
# The hot kernels (kernel_table.hpp) are compiled once per instruction-set path and chosen at
# run time; everything else once, for the build's target. One set of objects makes both the
# static archive and the shared library.
set(CMAKE_UNITY_BUILD OFF)  # see HGP_UNITY_BUILD
set(HGP_KERNEL_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/gp_kernels.cpp
                       ${CMAKE_CURRENT_SOURCE_DIR}/src/guard_fast_kernels.cpp
                       ${CMAKE_CURRENT_SOURCE_DIR}/src/linearised_kernels.cpp
                       ${CMAKE_CURRENT_SOURCE_DIR}/src/kernel_path.cpp)
file(GLOB HGP_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM HGP_RUNTIME_SOURCES ${HGP_KERNEL_SOURCES})
# The loader's checked file read (libc only) is the support library's, compiled in.
add_library(hgp_runtime_objects OBJECT ${HGP_RUNTIME_SOURCES} ${PROJECT_SOURCE_DIR}/support/input_file.cpp)
target_include_directories(hgp_runtime_objects
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/support)
target_link_libraries(hgp_runtime_objects PRIVATE Eigen3::Eigen)
# No FMA contraction: the guard must reproduce libsvm's decision values bit for bit,
# and rollouts must be bit-identical across builds of the same source.
# EIGEN_RUNTIME_NO_MALLOC lets tests prove the hot path never allocates.
set(HGP_RUNTIME_FLAGS -ffp-contract=off -fno-exceptions)
target_compile_options(hgp_runtime_objects PRIVATE ${HGP_RUNTIME_FLAGS})
target_compile_definitions(hgp_runtime_objects PRIVATE EIGEN_RUNTIME_NO_MALLOC
                           HGP_BUILD_DESCRIPTION="${HGP_BUILD_DESCRIPTION}")

# One object library per path: its kernels in namespace hgp::isa_<name>.
set(HGP_KERNEL_PATHS "")
set(HGP_KERNEL_OBJECTS "")
function(hgp_kernel_path name)
  add_library(hgp_kernels_${name} OBJECT ${HGP_KERNEL_SOURCES})
  target_include_directories(hgp_kernels_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
                                                         ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_compile_options(hgp_kernels_${name} PRIVATE ${HGP_RUNTIME_FLAGS} ${ARGN})
  target_compile_definitions(hgp_kernels_${name} PRIVATE HGP_ISA_NAMESPACE=isa_${name})
  set(HGP_KERNEL_PATHS ${HGP_KERNEL_PATHS} ${name} PARENT_SCOPE)
  set(HGP_KERNEL_OBJECTS ${HGP_KERNEL_OBJECTS} $<TARGET_OBJECTS:hgp_kernels_${name}> PARENT_SCOPE)
endfunction()
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  hgp_kernel_path(sse2)
  hgp_kernel_path(avx2 -mavx2 -mfma)
  hgp_kernel_path(avx512 -mavx512f -mavx2 -mfma)
  target_compile_definitions(hgp_runtime_objects PRIVATE HGP_KERNEL_PATHS_X86)
else()
  hgp_kernel_path(scalar)
endif()
set(HGP_KERNEL_PATHS ${HGP_KERNEL_PATHS} PARENT_SCOPE)

# The C API's version (hgp.h) names the shared library: libhgp.so.MAJOR.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/include/hgp/hgp.h HGP_API_LINES REGEX "^#define HGP_API_VERSION_(MAJOR|MINOR) ")
string(REGEX REPLACE ".*MAJOR ([0-9]+).*" "\\1" HGP_API_MAJOR "${HGP_API_LINES}")
string(REGEX REPLACE ".*MINOR ([0-9]+).*" "\\1" HGP_API_MINOR "${HGP_API_LINES}")
set(HGP_API_MAJOR ${HGP_API_MAJOR} PARENT_SCOPE)

add_library(hgp_runtime STATIC $<TARGET_OBJECTS:hgp_runtime_objects> ${HGP_KERNEL_OBJECTS})
add_library(hgp_runtime_shared SHARED $<TARGET_OBJECTS:hgp_runtime_objects> ${HGP_KERNEL_OBJECTS})
foreach(target hgp_runtime hgp_runtime_shared)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  set_target_properties(${target} PROPERTIES OUTPUT_NAME hgp EXPORT_NAME ${target})
endforeach()
set_target_properties(hgp_runtime PROPERTIES EXPORT_NAME runtime_static LINKER_LANGUAGE CXX)
set_target_properties(hgp_runtime_shared PROPERTIES EXPORT_NAME runtime
  VERSION ${HGP_API_MAJOR}.${HGP_API_MINOR}.0 SOVERSION ${HGP_API_MAJOR}
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hgp.map)
target_link_options(hgp_runtime_shared PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/hgp.map
                    -Wl,--no-undefined)
# The archive is C++ inside: a C program's link needs the C++ library.
target_link_libraries(hgp_runtime INTERFACE stdc++ m)
add_library(hgp::runtime ALIAS hgp_runtime)

# Internal headers for the model writer, tests and benchmarks that check the pieces one by one.
add_library(hgp_runtime_internal INTERFACE)
target_include_directories(hgp_runtime_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/support)
target_link_libraries(hgp_runtime_internal INTERFACE hgp_runtime Eigen3::Eigen)
