# File input and output and printable text, shared by every program and by the runtime's
# model loader and writer (libc only).
add_library(hgp_support STATIC support/input_file.cpp support/output_file.cpp
                               support/printable_text.cpp)
target_include_directories(hgp_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)

# libhgp: the runtime. Eigen only: no Ceres, libsvm or LCM headers here.
file(GLOB HGP_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hgp_runtime STATIC ${HGP_RUNTIME_SOURCES})
target_include_directories(hgp_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                       PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hgp_runtime PRIVATE Eigen3::Eigen hgp_support)
# No FMA contraction: the guard must reproduce libsvm's decision values bit for bit,
# and rollouts must be bit-identical across builds of the same source.
# EIGEN_RUNTIME_NO_MALLOC lets tests prove the hot path never allocates.
target_compile_options(hgp_runtime PRIVATE -ffp-contract=off -fno-exceptions)
target_compile_definitions(hgp_runtime PRIVATE EIGEN_RUNTIME_NO_MALLOC
                           HGP_BUILD_DESCRIPTION="${HGP_BUILD_DESCRIPTION}")
set_target_properties(hgp_runtime PROPERTIES OUTPUT_NAME hgp)

# Internal headers for tests and benchmarks that check the pieces one by one.
add_library(hgp_runtime_internal INTERFACE)
target_include_directories(hgp_runtime_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hgp_runtime_internal INTERFACE hgp_runtime Eigen3::Eigen)
