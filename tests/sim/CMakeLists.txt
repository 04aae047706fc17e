file(GLOB TEST_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(test_sim ${TEST_SIM_SOURCES})
target_link_libraries(test_sim PRIVATE hgp_catch_main hgp_sim hgp_io hgp_test_temp_dir)
catch_discover_tests(test_sim TEST_PREFIX "sim: ")

# hgp-sim arm --play against hgpd over LCM, inside a private network namespace with loopback
# multicast and ttl=0 (as tests/daemon does), so nothing leaves it.
add_test(NAME sim_arm_play_netns
         COMMAND unshare --net sh -c "ip link set lo up && ip route add 224.0.0.0/4 dev lo && ${CMAKE_CURRENT_SOURCE_DIR}/test_arm_play.sh $<TARGET_FILE_DIR:hgp-sim>")
# COST: one of the longest; see tests/daemon/CMakeLists.txt.
set_tests_properties(sim_arm_play_netns PROPERTIES TIMEOUT 120 COST 25)

# scripts/plot_plan.py's simulated cost against a hand computation (Debian's python3).
add_test(NAME sim_plot_plan COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_plot_plan.sh ${HGP_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/plot_plan.py)
