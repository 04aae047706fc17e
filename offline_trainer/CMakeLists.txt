# Shared file I/O for every program: trial CSV, scenario JSON (no Ceres, no libsvm).
file(GLOB HGP_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp)
list(REMOVE_DUPLICATES HGP_IO_SOURCES)
add_library(hgp_io STATIC ${HGP_IO_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/io/io_version.cpp)
# scenario.hpp fills the plain-C hgp_policy of hgp.h (header only; no link to the runtime).
target_include_directories(hgp_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/io ${PROJECT_SOURCE_DIR}/lib/include)
target_link_libraries(hgp_io PUBLIC hgp_support nlohmann_json::nlohmann_json Eigen3::Eigen)

# The trainer: Algorithm 1 with Ceres and libsvm.
file(GLOB HGP_TRAINER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hgp_trainer STATIC ${HGP_TRAINER_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/src/trainer_version.cpp)
target_include_directories(hgp_trainer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
# eval/baseline --plot (train_*_command.cpp) run scripts/plot_rollout.py with Debian's python3.
target_compile_definitions(hgp_trainer PRIVATE HGP_PYTHON3="${HGP_PYTHON3}" HGP_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
target_link_libraries(hgp_trainer PUBLIC hgp_io hgp_runtime hgp_runtime_internal Eigen3::Eigen Ceres::ceres
                      libsvm::svm Threads::Threads)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/hgp_train_main.cpp)
  add_executable(hgp-train hgp_train_main.cpp)
  target_link_libraries(hgp-train PRIVATE hgp_trainer)
  target_include_directories(hgp-train PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_definitions(hgp-train PRIVATE HGP_PYTHON3="${HGP_PYTHON3}"
                             HGP_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
endif()
