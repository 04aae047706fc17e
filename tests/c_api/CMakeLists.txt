# The C API from plain C11, against a model file written by make_test_model.
add_executable(make_test_model make_test_model.cpp)
target_link_libraries(make_test_model PRIVATE hgp_model_writer)
add_executable(c_api_smoke c_api_smoke.c)
set_target_properties(c_api_smoke PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
                      LINKER_LANGUAGE CXX)
target_compile_options(c_api_smoke PRIVATE -pedantic-errors)
target_link_libraries(c_api_smoke PRIVATE hgp_runtime m)

add_test(NAME c_api.make_model COMMAND make_test_model ${CMAKE_CURRENT_BINARY_DIR}/two_mode_test.hgpm)
set_tests_properties(c_api.make_model PROPERTIES FIXTURES_SETUP two_mode_model)
add_test(NAME c_api.c11_client_rollout COMMAND c_api_smoke ${CMAKE_CURRENT_BINARY_DIR}/two_mode_test.hgpm)
set_tests_properties(c_api.c11_client_rollout PROPERTIES FIXTURES_REQUIRED two_mode_model)
