# The Python module: the package needle (needle/__init__.py) around the extension
# needle._needle. In the build tree the package is complete in <build>/python/needle (so
# PYTHONPATH=<build>/python imports it); cmake --install puts it in NEEDLE_PYTHON_INSTALL_DIR.

# Debian's interpreter, the one python3-dev, python3-numpy and pybind11-dev serve (an
# interpreter earlier in PATH may have neither numpy nor the headers); another one with
# -DPython3_EXECUTABLE=<path>.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The interpreter the Python module is built for")
endif()
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

set(NEEDLE_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where cmake --install puts the package needle, relative to the prefix")

# NO_EXTRAS: no link-time optimisation (it triples the build; the work is in the static libraries).
pybind11_add_module(needle_python MODULE NO_EXTRAS src/module.cpp)
set_target_properties(needle_python PROPERTIES OUTPUT_NAME _needle
                                               LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/needle)
target_compile_options(needle_python PRIVATE ${NEEDLE_WARNINGS})
target_link_libraries(needle_python PRIVATE needle_planner needle_io needle_verify needle_flight)

configure_file(needle/__init__.py ${CMAKE_CURRENT_BINARY_DIR}/needle/__init__.py COPYONLY)
install(TARGETS needle_python LIBRARY DESTINATION ${NEEDLE_PYTHON_INSTALL_DIR}/needle COMPONENT python)
install(FILES needle/__init__.py DESTINATION ${NEEDLE_PYTHON_INSTALL_DIR}/needle COMPONENT python)

# The Python tests on the build tree's module, against the build tree's command line
# (scripts/test_package.sh runs them again on the installed module).
if(NEEDLE_BUILD_TESTS)
  add_test(NAME python_tests
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};NEEDLE_CLI=$<TARGET_FILE:needle>" TIMEOUT 600)
endif()
