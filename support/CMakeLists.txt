# hgp::support - what every program shares and the runtime does not need: strict flags,
# checked file input and output, printable text, seed mixing, clocks, parallel_for and the
# shipped data files. (The runtime compiles input_file.cpp into itself and includes
# seed_mix.hpp; both are libc-only.)
add_library(hgp_support STATIC data_files.cpp flag_parser.cpp input_file.cpp output_file.cpp
                               parallel_for.cpp printable_text.cpp)
add_library(hgp::support ALIAS hgp_support)
target_include_directories(hgp_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(hgp_support PRIVATE HGP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(hgp_support PUBLIC Threads::Threads)
