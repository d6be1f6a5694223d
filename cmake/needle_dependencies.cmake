# The packages each component of needle needs: read by needle's own build (find_package ...
# REQUIRED) and, installed beside needleConfig.cmake, by a user's find_package(needle), which
# looks for the dependencies of the components asked for only (find_dependency). Every
# package is a Debian 12 one (scripts/setup.sh).
#
# The libraries are static, so a user links what they link privately too: nanoflann,
# liblbfgs, ALGLIB, yaml-cpp, liblzf, FCL, MuJoCo and nlohmann_json appear here although no
# installed header includes them.

# find_package(<args> REQUIRED) in needle's build, find_dependency(<args>) in the config file.
macro(_needle_dependency)
  if(NEEDLE_CONFIG_MODE)
    find_dependency(${ARGV})
  else()
    find_package(${ARGV} REQUIRED)
  endif()
endmacro()

# A library found with pkg-config, as the imported target PkgConfig::<prefix>.
macro(_needle_pkg_config_dependency prefix module)
  _needle_dependency(PkgConfig)
  if(NOT TARGET PkgConfig::${prefix})
    pkg_check_modules(${prefix} QUIET IMPORTED_TARGET ${module})
    if(NOT ${prefix}_FOUND)
      if(NEEDLE_CONFIG_MODE)
        set(needle_FOUND FALSE)
        set(needle_NOT_FOUND_MESSAGE "needle needs ${module} (pkg-config), which was not found")
        return()
      endif()
      message(FATAL_ERROR "needle needs ${module} (pkg-config), which was not found")
    endif()
  endif()
endmacro()

# The dependencies of one component: planner, io, verify, flight or viz.
macro(needle_find_component_dependencies component)
  if("${component}" STREQUAL "planner")
    _needle_dependency(Eigen3 3.4 NO_MODULE)
    _needle_dependency(nanoflann)
    _needle_pkg_config_dependency(LBFGS liblbfgs)
  elseif("${component}" STREQUAL "io")
    _needle_dependency(yaml-cpp)
    _needle_dependency(liblzf)
    _needle_dependency(nlohmann_json)
  elseif("${component}" STREQUAL "verify")
    _needle_dependency(fcl)
  elseif("${component}" STREQUAL "flight")
    _needle_dependency(mujoco)
    _needle_dependency(yaml-cpp)
  elseif("${component}" STREQUAL "viz")
    _needle_dependency(nlohmann_json)
  endif()
endmacro()
