# libFuzzer targets (issue 9): the model loader, hgpd's raw request validator, hgpd's LCM
# datagram/fragment receive path, the trial CSV reader, the scenario JSON reader. Only with -DHGP_FUZZ=ON and clang;
# scripts/fuzz.sh configures build-fuzz with the whole project instrumented
# (-fsanitize=fuzzer-no-link,address,undefined in CMAKE_CXX_FLAGS) and runs each target
# on its seed corpus in tests/fuzz/corpus/<target>/.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HGP_FUZZ=ON needs clang: -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
endif()
set(HGP_FUZZ_TARGETS fuzz_model_load fuzz_request_validator fuzz_lcm_frames fuzz_trial_csv
                     fuzz_scenario_json)
foreach(target ${HGP_FUZZ_TARGETS})
  add_executable(${target} ${target}.cpp)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
target_link_libraries(fuzz_model_load PRIVATE hgp_runtime_internal)
target_link_libraries(fuzz_request_validator PRIVATE hgpd_server)
target_link_libraries(fuzz_lcm_frames PRIVATE hgpd_server)
target_link_libraries(fuzz_trial_csv PRIVATE hgp_io)
target_link_libraries(fuzz_scenario_json PRIVATE hgp_io)
add_custom_target(fuzz_targets DEPENDS ${HGP_FUZZ_TARGETS})
# Writes the request and datagram seeds (not run by the build; see corpus/README.md).
add_executable(fuzz_make_seed_corpus make_seed_corpus.cpp)
target_include_directories(fuzz_make_seed_corpus PRIVATE ${PROJECT_SOURCE_DIR}/tests/daemon ${PROJECT_SOURCE_DIR}/tests/lib)
target_link_libraries(fuzz_make_seed_corpus PRIVATE hgpd_server hgp_client hgp_model_writer hgp_io)
