# Runtime tests: built with EIGEN_RUNTIME_NO_MALLOC like the runtime itself.
file(GLOB TEST_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(test_lib ${TEST_LIB_SOURCES})
target_link_libraries(test_lib PRIVATE hgp_catch_main hgp_test_allocation_counter hgp_test_temp_dir hgp_runtime_internal hgp_model_writer hgp_support libsvm::svm)
target_compile_definitions(test_lib PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(test_lib PRIVATE -ffp-contract=off)
catch_discover_tests(test_lib TEST_PREFIX "lib: ")

# The per-instruction-set kernel objects share no inline code with each other (kernel_table.hpp).
set(HGP_KERNEL_OBJECTS "")
foreach(path ${HGP_KERNEL_PATHS})
  list(APPEND HGP_KERNEL_OBJECTS $<TARGET_OBJECTS:hgp_kernels_${path}>)
endforeach()
add_test(NAME lib_kernel_objects_keep_their_symbols_to_their_path
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_kernel_symbols.sh ${HGP_KERNEL_OBJECTS}
         COMMAND_EXPAND_LISTS)
