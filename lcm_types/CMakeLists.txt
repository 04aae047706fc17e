# hgp::lcm_types: the LCM message types of package hgp. lcm-gen (Debian's 1.3.1 defaults to
# C++98) writes C++11 headers and Python classes into the build tree; targets link
# hgp_lcm_types to see <hgp/*.hpp>.
file(GLOB HGP_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
set(HGP_LCM_CPP_DIR ${CMAKE_CURRENT_BINARY_DIR}/cpp)
set(HGP_LCM_PY_DIR ${CMAKE_CURRENT_BINARY_DIR}/python)

set(HGP_LCM_OUTPUTS)
foreach(lcm_file ${HGP_LCM_FILES})
  # hgp_rollout_request_t.lcm declares package hgp, struct rollout_request_t.
  get_filename_component(stem ${lcm_file} NAME_WE)
  string(REGEX REPLACE "^hgp_" "" type_name ${stem})
  list(APPEND HGP_LCM_OUTPUTS ${HGP_LCM_CPP_DIR}/hgp/${type_name}.hpp
                              ${HGP_LCM_PY_DIR}/hgp/${type_name}.py)
endforeach()

add_custom_command(
  OUTPUT ${HGP_LCM_OUTPUTS} ${HGP_LCM_PY_DIR}/hgp/__init__.py
  COMMAND ${CMAKE_COMMAND} -E make_directory ${HGP_LCM_CPP_DIR} ${HGP_LCM_PY_DIR}
  COMMAND ${LCM_GEN} --cpp --cpp-std=c++11 --cpp-hpath ${HGP_LCM_CPP_DIR} ${HGP_LCM_FILES}
  COMMAND ${LCM_GEN} --python --ppath ${HGP_LCM_PY_DIR} ${HGP_LCM_FILES}
  DEPENDS ${HGP_LCM_FILES}
  COMMENT "lcm-gen: hgp message types (C++11, Python)"
  VERBATIM)
add_custom_target(hgp_lcm_types_gen DEPENDS ${HGP_LCM_OUTPUTS})

add_library(hgp_lcm_types INTERFACE)
add_library(hgp::lcm_types ALIAS hgp_lcm_types)
add_dependencies(hgp_lcm_types hgp_lcm_types_gen)
target_include_directories(hgp_lcm_types INTERFACE $<BUILD_INTERFACE:${HGP_LCM_CPP_DIR}>
                                                   $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(hgp_lcm_types INTERFACE PkgConfig::LCM)
# For scripts: PYTHONPATH=${HGP_LCM_PYTHON_DIR} (needs the lcm Python module to publish).
set(HGP_LCM_PYTHON_DIR ${HGP_LCM_PY_DIR} CACHE INTERNAL "Generated Python LCM types")
set(HGP_LCM_FILES ${HGP_LCM_FILES} PARENT_SCOPE)
set(HGP_LCM_CPP_DIR ${HGP_LCM_CPP_DIR} PARENT_SCOPE)
set(HGP_LCM_PY_DIR ${HGP_LCM_PY_DIR} PARENT_SCOPE)
