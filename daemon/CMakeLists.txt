# hgpd (the LCM rollout daemon) and hgp-client. The pieces live in hgpd_core so tests
# can drive the validator, queue, workers and intake in-process without LCM.
set(HGPD_CORE_SOURCES
  src/admission.cpp src/batch_client.cpp src/batch_response.cpp src/batch_values.cpp src/cost_model.cpp src/cost_tracker.cpp src/daemon.cpp src/daemon_options.cpp
  src/daemon_stats.cpp src/lcm_url.cpp src/reject_reason.cpp
  src/request_intake.cpp src/request_queue.cpp src/request_validator.cpp
  src/request_values.cpp src/response_encoder.cpp src/response_reader.cpp
  src/rollout_client.cpp src/serving_model.cpp src/status_report.cpp src/thread_placement.cpp src/udpm_receiver.cpp src/worker.cpp)
add_library(hgpd_core STATIC ${HGPD_CORE_SOURCES})
target_include_directories(hgpd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hgpd_core PUBLIC hgp_runtime hgp_io hgp_lcm_types PkgConfig::LCM Threads::Threads)  # hgp_io: the shared flag parser
add_dependencies(hgpd_core hgp_lcm_types_gen)  # generated headers before compiling

# Scenario JSON and output formats: the client side only.
add_library(hgpd_client_io STATIC src/request_builder.cpp src/mixture_output.cpp)
target_link_libraries(hgpd_client_io PUBLIC hgpd_core hgp_io nlohmann_json::nlohmann_json)

add_executable(hgpd hgpd_main.cpp)
target_link_libraries(hgpd PRIVATE hgpd_core)

add_executable(hgp-client hgp_client_main.cpp)
target_link_libraries(hgp-client PRIVATE hgpd_client_io)

# An example planner on top of batch cost requests (hgp_plan_main.cpp).
add_executable(hgp-plan hgp_plan_main.cpp)
target_link_libraries(hgp-plan PRIVATE hgpd_client_io hgp_sim)  # hgp_sim: --simulate
