# hgp::protocol: what hgpd and its clients agree on: the LCM types, the URL checks, the
# replies' wire layout (status codes, headers, sizes, the batch reply), the channels, the
# status reader and the group's daemon ids and rendezvous weight.
add_library(hgp_protocol STATIC protocol/batch_response.cpp protocol/group_protocol.cpp protocol/lcm_url.cpp
                                protocol/propagation.cpp
                                protocol/response_encoder.cpp protocol/status_reader.cpp)
add_library(hgp::protocol ALIAS hgp_protocol)
target_include_directories(hgp_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/protocol)
target_link_libraries(hgp_protocol PUBLIC hgp_lcm_types hgp_runtime PkgConfig::LCM)

# hgp::daemon_server: hgpd's pieces (validator, admission, queue, workers, intake, status) in
# a library so tests can drive them in-process without LCM. No client code, no JSON.
set(HGPD_SERVER_SOURCES
  src/admission.cpp src/batch_reply_size.cpp src/batch_values.cpp
  src/cost_model.cpp src/cost_tracker.cpp src/daemon.cpp src/daemon_options.cpp
  src/daemon_stats.cpp src/group_membership.cpp src/reject_reason.cpp
  src/request_intake.cpp src/request_queue.cpp src/request_validator.cpp
  src/request_values.cpp src/serving_model.cpp src/status_report.cpp
  src/thread_placement.cpp src/udpm_receiver.cpp src/worker.cpp)
add_library(hgpd_server STATIC ${HGPD_SERVER_SOURCES})
add_library(hgp::daemon_server ALIAS hgpd_server)
target_include_directories(hgpd_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hgpd_server PUBLIC hgp_runtime hgp_protocol hgp_support Threads::Threads)

# hgp::client: building requests from scenario JSON, sending them, reading replies, writing
# mixtures out (hgp-client, hgp-sim arm --play, hgp-bench daemon). hgpd does not link it.
add_library(hgp_client STATIC client/batch_client.cpp client/request_builder.cpp client/mixture_output.cpp
                              client/response_reader.cpp client/rollout_client.cpp)
add_library(hgp::client ALIAS hgp_client)
target_include_directories(hgp_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/client)
target_link_libraries(hgp_client PUBLIC hgp_protocol hgp_io hgp_support nlohmann_json::nlohmann_json)

add_executable(hgpd hgpd_main.cpp)
target_link_libraries(hgpd PRIVATE hgpd_server)

add_executable(hgp-client hgp_client_main.cpp)
target_link_libraries(hgp-client PRIVATE hgp_client)

# An example planner on top of batch cost requests (hgp_plan_main.cpp).
add_library(hgp_planner STATIC planner/cross_entropy.cpp planner/plan_cost.cpp planner/policy_family.cpp)
target_include_directories(hgp_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hgp_planner PUBLIC hgp_client)
add_executable(hgp-plan hgp_plan_main.cpp)
target_link_libraries(hgp-plan PRIVATE hgp_planner)
