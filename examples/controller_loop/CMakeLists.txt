# Built against an installed hgp: cmake -S . -B build -DCMAKE_PREFIX_PATH=PREFIX
cmake_minimum_required(VERSION 3.18)
project(hgp_controller_loop LANGUAGES CXX)
find_package(hgp 0.2 REQUIRED)
add_executable(controller_loop controller_loop.cpp)
target_compile_features(controller_loop PRIVATE cxx_std_17)
target_link_libraries(controller_loop PRIVATE hgp::runtime)
