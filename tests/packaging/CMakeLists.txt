# The installed hgp as a user sees it (issue 17): install into a temporary prefix, build the
# examples against it with find_package and pkg-config, run them, run the Python client
# against the installed hgpd, inside a private network namespace (LCM, ttl=0).
# scripts/deps.sh makes the virtual environment with LCM's Python module.
set(HGP_PYTHON_VENV "${PROJECT_SOURCE_DIR}/.venv" CACHE PATH "Virtual environment with LCM's Python module (scripts/deps.sh)")
add_test(NAME packaging_install_examples_netns
         COMMAND unshare --net sh -c "ip link set lo up && ip route add 224.0.0.0/4 dev lo && ${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} $<TARGET_FILE:hgpd_test_fixture> ${HGP_PYTHON_VENV}/bin/python")
set_tests_properties(packaging_install_examples_netns PROPERTIES TIMEOUT 300)
add_test(NAME packaging_debian_package COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_debian_package.sh ${CMAKE_BINARY_DIR})
set_tests_properties(packaging_debian_package PROPERTIES TIMEOUT 300)
# COST: among the longest of the release suite; see tests/daemon/CMakeLists.txt.
set_tests_properties(packaging_install_examples_netns packaging_debian_package PROPERTIES COST 5)
