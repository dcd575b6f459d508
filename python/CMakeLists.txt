# The Python module `tendril` (pybind11) over the public API. CMake takes the first python3 that
# can import numpy and pybind11: TENDRIL_PYTHON if given, then Debian's /usr/bin/python3, then the
# one on PATH; another python3 earlier on PATH without numpy (pyenv, a venv) does not break the
# build. The module lands in build/python/ (importable with PYTHONPATH=build/python) with its
# type stubs, and `cmake --install` puts both where that interpreter looks (TENDRIL_PYTHON_INSTALL_DIR).
set(TENDRIL_PYTHON "" CACHE FILEPATH "python3 to build the module for (default: the first with numpy and pybind11)")
find_program(TENDRIL_PATH_PYTHON3 NAMES python3 NO_CACHE)
set(_tendril_py "")
foreach(candidate IN ITEMS ${TENDRIL_PYTHON} /usr/bin/python3 ${TENDRIL_PATH_PYTHON3})
  if(candidate AND EXISTS "${candidate}")
    execute_process(COMMAND "${candidate}" -c "import numpy, pybind11; print(pybind11.get_cmake_dir())"
                    RESULT_VARIABLE _rc OUTPUT_VARIABLE _cmakedir ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(_rc EQUAL 0)
      set(_tendril_py "${candidate}")
      break()
    endif()
  endif()
endforeach()
if(NOT _tendril_py)
  message(FATAL_ERROR "The Python module needs a python3 with numpy and pybind11 (Debian: python3-dev "
                      "python3-numpy python3-pybind11; scripts/setup.sh installs them), or -DTENDRIL_BUILD_PYTHON=OFF")
endif()
set(Python_EXECUTABLE "${_tendril_py}" CACHE FILEPATH "the interpreter the module is built for" FORCE)
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED HINTS "${_cmakedir}")
message(STATUS "Python module for ${Python_EXECUTABLE} (${Python_VERSION}), pybind11 ${pybind11_VERSION}")

pybind11_add_module(tendril_python NO_EXTRAS tendril_module.cpp)  # NO_EXTRAS: no LTO link (minutes on 2 cores)
set_target_properties(tendril_python PROPERTIES OUTPUT_NAME tendril LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(tendril_python PRIVATE tendril_api tendril_warnings)
# the engine's static libraries stay inside the module (no symbol of theirs exported)
target_link_options(tendril_python PRIVATE -Wl,--exclude-libs,ALL)
add_custom_command(TARGET tendril_python POST_BUILD
                   COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/tendril.pyi ${PROJECT_BINARY_DIR}/python/tendril.pyi)

execute_process(COMMAND "${Python_EXECUTABLE}" -c
                "import sys; print(f'python{sys.version_info.major}.{sys.version_info.minor}')"
                OUTPUT_VARIABLE _pyver OUTPUT_STRIP_TRAILING_WHITESPACE)
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(_default_pydir "lib/python3/dist-packages")          # Debian's own packages
else()
  set(_default_pydir "lib/${_pyver}/dist-packages")        # Debian's python also looks in /usr/local/lib/pythonX.Y/dist-packages
endif()
set(TENDRIL_PYTHON_INSTALL_DIR "${_default_pydir}" CACHE STRING "where cmake --install puts the module, relative to the prefix")
install(TARGETS tendril_python LIBRARY DESTINATION ${TENDRIL_PYTHON_INSTALL_DIR})
install(FILES tendril.pyi DESTINATION ${TENDRIL_PYTHON_INSTALL_DIR})
