# What several test executables share: the allocation counter (it replaces operator new and
# the malloc family, so it is linked into every test executable that proves no allocation).
add_library(hgp_test_allocation_counter OBJECT allocation_counter.cpp)
target_include_directories(hgp_test_allocation_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The per-test scratch directory (temp_dir.hpp), header only.
add_library(hgp_test_temp_dir INTERFACE)
target_include_directories(hgp_test_temp_dir INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
