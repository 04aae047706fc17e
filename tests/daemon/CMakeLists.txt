# Daemon tests. In-process ones (no network) are discovered as usual; the ones that send
# LCM traffic are tagged [.][lcm] (hidden) and run only inside a private network
# namespace with loopback multicast and ttl=0, so nothing leaves it.
set(TEST_DAEMON_SOURCES
  test_admission.cpp test_request_queue.cpp
  test_request_validator.cpp test_request_values.cpp test_response_encoder.cpp
  test_worker.cpp test_daemon_lcm.cpp test_udpm_receiver.cpp test_daemon_options.cpp
  test_group_membership.cpp test_status_reader.cpp test_batch_worker.cpp test_batch_lcm.cpp test_planner.cpp
  test_propagation.cpp)
add_executable(test_daemon ${TEST_DAEMON_SOURCES})
target_include_directories(test_daemon PRIVATE ${PROJECT_SOURCE_DIR}/tests/lib)
target_link_libraries(test_daemon PRIVATE hgp_catch_main hgp_test_allocation_counter hgpd_server hgp_client hgp_planner hgp_model_writer)
catch_discover_tests(test_daemon TEST_PREFIX "daemon: ")

# Writes a synthetic model and a scenario for the script tests.
add_executable(hgpd_test_fixture hgpd_test_fixture_main.cpp)
target_include_directories(hgpd_test_fixture PRIVATE ${PROJECT_SOURCE_DIR}/tests/lib)
target_link_libraries(hgpd_test_fixture PRIVATE hgp_model_writer hgp_io)

set(HGP_NETNS_PREFIX "ip link set lo up && ip route add 224.0.0.0/4 dev lo &&")
add_test(NAME daemon_lcm_netns
         COMMAND unshare --net sh -c "${HGP_NETNS_PREFIX} $<TARGET_FILE:test_daemon> [lcm]")
add_test(NAME daemon_signals_netns
         COMMAND unshare --net sh -c "${HGP_NETNS_PREFIX} ${CMAKE_CURRENT_SOURCE_DIR}/hgpd_signals_test.sh $<TARGET_FILE_DIR:hgpd> $<TARGET_FILE:hgpd_test_fixture>")
set_tests_properties(daemon_lcm_netns
                     daemon_signals_netns
                     PROPERTIES TIMEOUT 120)

# Fault tests (issue 9): traffic generator, then one script per fault, each in its own
# private network namespace.
add_executable(hgpd_fault_tool hgpd_fault_tool.cpp)
target_link_libraries(hgpd_fault_tool PRIVATE hgp_client hgpd_server)  # raw datagrams through the receiver's sender
foreach(fault lcm_fragment restart bad_reload burst nonfinite oversized)
  add_test(NAME daemon_fault_${fault}_netns
           COMMAND unshare --net sh -c "${HGP_NETNS_PREFIX} ${CMAKE_CURRENT_SOURCE_DIR}/test_fault_${fault}.sh $<TARGET_FILE_DIR:hgpd> $<TARGET_FILE:hgpd_test_fixture> $<TARGET_FILE:hgpd_fault_tool>")
  set_tests_properties(daemon_fault_${fault}_netns PROPERTIES TIMEOUT 120)
endforeach()
# The burst sends 10,000 requests in ~40 ms and needs every one answered: the socket
# buffers (8 MB; a small datagram costs several times its size there) drain only while
# hgpd's receive thread and the tool's get a core. Next to another test on the 2 cores,
# 2,484 went unanswered (CI, 2026-12-12; most likely a starved receiver's buffer
# overflowing); alone it passed 3 of 3. So it runs alone.
set_tests_properties(daemon_fault_burst_netns PROPERTIES RUN_SERIAL TRUE)
# COST: a clean clone has no ctest timing data, so ctest starts tests in the order they are
# declared, and these, declared after the discovered Catch2 tests, came last: the longest of
# them (mostly waiting on timers and restarts) ran on with the other core idle. A COST starts
# them first (roughly their seconds under ASan).
set_tests_properties(daemon_lcm_netns PROPERTIES COST 10)
set_tests_properties(daemon_signals_netns daemon_fault_restart_netns PROPERTIES COST 5)
# Issue 21: three daemons share one request channel; a kill, a join (group tool + script).
add_executable(hgpd_group_tool hgpd_group_tool.cpp)
target_link_libraries(hgpd_group_tool PRIVATE hgp_client hgpd_server)  # encode_status for the junk statuses
add_test(NAME daemon_group_netns
         COMMAND unshare --net sh -c "${HGP_NETNS_PREFIX} ${CMAKE_CURRENT_SOURCE_DIR}/test_group.sh $<TARGET_FILE_DIR:hgpd> $<TARGET_FILE:hgpd_test_fixture> $<TARGET_FILE:hgpd_group_tool>")
set_tests_properties(daemon_group_netns PROPERTIES TIMEOUT 120 COST 25)
# hgp-plan against hgpd, its report and policy file, and hgp-sim --policy's refusals.
add_test(NAME daemon_plan_netns
         COMMAND unshare --net sh -c "${HGP_NETNS_PREFIX} ${CMAKE_CURRENT_SOURCE_DIR}/test_plan.sh $<TARGET_FILE_DIR:hgpd> $<TARGET_FILE:hgpd_test_fixture>")
set_tests_properties(daemon_plan_netns PROPERTIES TIMEOUT 180)
# Under ASan + UBSan (build-asan) the LCM end-to-end tests run ~10x slower (1 MB replies
# encoded and checked under instrumentation: ~100 s on a busy 2-core machine): same tests,
# a longer limit.
if(HGP_SANITIZE)
  set_tests_properties(daemon_lcm_netns daemon_signals_netns PROPERTIES TIMEOUT 600)
endif()
