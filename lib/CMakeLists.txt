# File input and output and printable text, shared by every program and by the runtime's
# model loader and writer (libc only).
add_library(hgp_support STATIC support/input_file.cpp support/output_file.cpp
                               support/printable_text.cpp)
target_include_directories(hgp_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)

# libhgp: the runtime. Eigen only: no Ceres, libsvm or LCM headers here.
# The hot kernels (kernel_table.hpp) are compiled once per instruction-set path and
# chosen at run time; everything else once, for the build's target.
set(HGP_KERNEL_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/gp_kernels.cpp
                       ${CMAKE_CURRENT_SOURCE_DIR}/src/guard_fast_kernels.cpp
                       ${CMAKE_CURRENT_SOURCE_DIR}/src/kernel_path.cpp)
file(GLOB HGP_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM HGP_RUNTIME_SOURCES ${HGP_KERNEL_SOURCES})
add_library(hgp_runtime STATIC ${HGP_RUNTIME_SOURCES})
target_include_directories(hgp_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                       PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hgp_runtime PRIVATE Eigen3::Eigen hgp_support)
# No FMA contraction: the guard must reproduce libsvm's decision values bit for bit,
# and rollouts must be bit-identical across builds of the same source.
# EIGEN_RUNTIME_NO_MALLOC lets tests prove the hot path never allocates.
set(HGP_RUNTIME_FLAGS -ffp-contract=off -fno-exceptions)
target_compile_options(hgp_runtime PRIVATE ${HGP_RUNTIME_FLAGS})
target_compile_definitions(hgp_runtime PRIVATE EIGEN_RUNTIME_NO_MALLOC
                           HGP_BUILD_DESCRIPTION="${HGP_BUILD_DESCRIPTION}")
set_target_properties(hgp_runtime PROPERTIES OUTPUT_NAME hgp)

# One object library per path: its kernels in namespace hgp::isa_<name>.
set(HGP_KERNEL_PATHS "")
function(hgp_kernel_path name)
  add_library(hgp_kernels_${name} OBJECT ${HGP_KERNEL_SOURCES})
  target_include_directories(hgp_kernels_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
                                                         ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_compile_options(hgp_kernels_${name} PRIVATE ${HGP_RUNTIME_FLAGS} ${ARGN})
  target_compile_definitions(hgp_kernels_${name} PRIVATE HGP_ISA_NAMESPACE=isa_${name})
  target_sources(hgp_runtime PRIVATE $<TARGET_OBJECTS:hgp_kernels_${name}>)
  set(HGP_KERNEL_PATHS ${HGP_KERNEL_PATHS} ${name} PARENT_SCOPE)
endfunction()
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  hgp_kernel_path(sse2)
  hgp_kernel_path(avx2 -mavx2 -mfma)
  hgp_kernel_path(avx512 -mavx512f -mavx2 -mfma)
  target_compile_definitions(hgp_runtime PRIVATE HGP_KERNEL_PATHS_X86)
else()
  hgp_kernel_path(scalar)
endif()
set(HGP_KERNEL_PATHS ${HGP_KERNEL_PATHS} PARENT_SCOPE)

# Internal headers for tests and benchmarks that check the pieces one by one.
add_library(hgp_runtime_internal INTERFACE)
target_include_directories(hgp_runtime_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hgp_runtime_internal INTERFACE hgp_runtime Eigen3::Eigen)
