file(GLOB TEST_TRAINER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(test_trainer ${TEST_TRAINER_SOURCES})
target_link_libraries(test_trainer PRIVATE hgp_catch_main hgp_trainer hgp_test_temp_dir)
target_include_directories(test_trainer PRIVATE ${PROJECT_SOURCE_DIR}/tests/lib)  # synthetic_model.hpp
target_link_libraries(test_trainer PRIVATE hgp_sim)  # the sliding-mass end-to-end test
target_compile_definitions(test_trainer PRIVATE HGP_PYTHON3="${HGP_PYTHON3}")
catch_discover_tests(test_trainer TEST_PREFIX "trainer: ")

# Output and input paths through the programs themselves (issue 16); no network traffic.
add_test(NAME trainer_program_files
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_program_files.sh $<TARGET_FILE_DIR:hgp-train>
                 $<TARGET_FILE:hgpd_test_fixture>)
set_tests_properties(trainer_program_files PROPERTIES TIMEOUT 120)
