# Built against an installed hgp: cmake -S . -B build -DCMAKE_PREFIX_PATH=PREFIX
cmake_minimum_required(VERSION 3.18)
project(hgp_c_rollout LANGUAGES C)
find_package(hgp 0.2 REQUIRED)
add_executable(c_rollout c_rollout.c)
set_target_properties(c_rollout PROPERTIES C_STANDARD 11)
target_link_libraries(c_rollout PRIVATE hgp::runtime)
# The same program against the static archive (it carries -lstdc++ -lm for a C linker).
add_executable(c_rollout_static c_rollout.c)
set_target_properties(c_rollout_static PROPERTIES C_STANDARD 11)
target_link_libraries(c_rollout_static PRIVATE hgp::runtime_static)
