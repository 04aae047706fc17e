# hgp-sim: the sliding mass and the MuJoCo arm, dataset generation and LCM playback.
# Debian 12's libmujoco-dev puts /usr/include/libqhull_r/ on mujoco::mujoco's include path
# without depending on libqhull-dev (MuJoCo's public headers do not need it): keep only the
# include directories that exist, or CMake refuses to generate.
get_target_property(HGP_MUJOCO_INCLUDES mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
set(HGP_MUJOCO_EXISTING_INCLUDES)
foreach(dir IN LISTS HGP_MUJOCO_INCLUDES)
  if(EXISTS "${dir}")
    list(APPEND HGP_MUJOCO_EXISTING_INCLUDES "${dir}")
  endif()
endforeach()
set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${HGP_MUJOCO_EXISTING_INCLUDES}")

file(GLOB HGP_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# arm --play talks LCM to hgpd: it lives in its own library so the simulator stays LCM-free.
list(FILTER HGP_SIM_SOURCES EXCLUDE REGEX "/arm_play\\.cpp$")
add_library(hgp_sim STATIC ${HGP_SIM_SOURCES})
target_include_directories(hgp_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hgp_sim PUBLIC hgp_io hgp_support Eigen3::Eigen mujoco::mujoco)

# --play infers the initial mode with the runtime and asks hgpd through the client library.
add_library(hgp_sim_play STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/arm_play.cpp)
target_link_libraries(hgp_sim_play PUBLIC hgp_sim hgp_client hgp_runtime)

add_executable(hgp-sim hgp_sim_main.cpp)
target_link_libraries(hgp-sim PRIVATE hgp_sim hgp_sim_play)
# arm-plot runs plot_arm.py with Debian's python3.
target_compile_definitions(hgp-sim PRIVATE HGP_PYTHON3="${HGP_PYTHON3}")
