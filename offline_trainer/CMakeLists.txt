# hgp::model_writer: ModelSpec -> the flat model file, and the exact GP's runtime arrays
# (allocating Eigen code: the trainer's side of the file, never linked into the runtime).
add_library(hgp_model_writer STATIC model_writer/model_writer.cpp model_writer/gp_builder.cpp)
add_library(hgp::model_writer ALIAS hgp_model_writer)
target_include_directories(hgp_model_writer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/model_writer)
target_link_libraries(hgp_model_writer PUBLIC hgp_runtime Eigen3::Eigen PRIVATE hgp_runtime_internal hgp_support)

# hgp::io: trial CSV and scenario JSON, the files the trainer, the simulator and the client read.
add_library(hgp_io STATIC io/trial_csv.cpp io/scenario.cpp)
add_library(hgp::io ALIAS hgp_io)
# scenario.hpp fills the plain-C hgp_policy of hgp.h (header only; no link to the runtime).
target_include_directories(hgp_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/io ${PROJECT_SOURCE_DIR}/lib/include)
target_link_libraries(hgp_io PUBLIC hgp_support nlohmann_json::nlohmann_json Eigen3::Eigen)

# The trainer: Algorithm 1 with Ceres and libsvm.
file(GLOB HGP_TRAINER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hgp_trainer STATIC ${HGP_TRAINER_SOURCES})
# LibsvmGuard::Impl holds types of the file's anonymous namespace: fine in its own translation
# unit, a -Wsubobject-linkage warning when the file is included into a unity source.
set_source_files_properties(src/guard_trainer.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# Eigen and the JSON reader are most of each trainer file's parse time: parsed once.
target_precompile_headers(hgp_trainer PRIVATE <Eigen/Dense> <nlohmann/json.hpp> <algorithm> <cmath>
                          <string> <vector>)
target_include_directories(hgp_trainer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
# eval/baseline --plot (train_*_command.cpp) run plot_rollout.py with Debian's python3.
target_compile_definitions(hgp_trainer PRIVATE HGP_PYTHON3="${HGP_PYTHON3}" HGP_VERSION="${PROJECT_VERSION}")
# model_inspect reads the file's layout table; eval checks a model's CRC.
target_link_libraries(hgp_trainer PUBLIC hgp_io hgp_model_writer hgp_runtime hgp_support Eigen3::Eigen
                      Ceres::ceres libsvm::svm PRIVATE hgp_runtime_internal)

add_executable(hgp-train hgp_train_main.cpp)
target_link_libraries(hgp-train PRIVATE hgp_trainer)
target_compile_definitions(hgp-train PRIVATE HGP_PYTHON3="${HGP_PYTHON3}")
