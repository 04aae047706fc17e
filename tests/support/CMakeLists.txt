# hgp::support: flags, file input, printable text (the output file's tests are in tests/lib:
# they write model files).
file(GLOB TEST_SUPPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(test_support ${TEST_SUPPORT_SOURCES})
target_link_libraries(test_support PRIVATE hgp_catch_main hgp_support hgp_test_temp_dir)
catch_discover_tests(test_support TEST_PREFIX "support: ")
