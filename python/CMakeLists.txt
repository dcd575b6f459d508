# The Python module `tendril` (pybind11) over the public API, for TENDRIL_PYTHON (or
# Python_EXECUTABLE) when given, which must have numpy and pybind11; else the first python3 that
# has them of Debian's /usr/bin/python3 and the one on PATH, so another python3 earlier on PATH
# without numpy (pyenv, a venv) does not break the build. The module lands in build/python/
# (importable with PYTHONPATH=build/python) with its type stubs; `cmake --install` puts both where
# that interpreter looks under the install prefix (TENDRIL_PYTHON_INSTALL_DIR).
set(TENDRIL_PYTHON "" CACHE STRING "python3 to build the module for, a path or a name on PATH (default: the first with numpy and pybind11)")
if(TENDRIL_SANITIZE)
  message(FATAL_ERROR "TENDRIL_BUILD_PYTHON with TENDRIL_SANITIZE: a python3 process cannot load a module built with "
                      "the sanitizers' runtime; configure the sanitized build with -DTENDRIL_BUILD_PYTHON=OFF")
endif()
# An interpreter the user named (TENDRIL_PYTHON, or pybind11's own Python_EXECUTABLE) must have what
# the module needs; otherwise the first that does among Debian's and the one on PATH.
set(_tendril_named "${TENDRIL_PYTHON}")
if(NOT _tendril_named AND Python_EXECUTABLE AND NOT Python_EXECUTABLE STREQUAL "${TENDRIL_CHOSEN_PYTHON}")
  set(_tendril_named "${Python_EXECUTABLE}")
endif()
if(_tendril_named AND NOT IS_ABSOLUTE "${_tendril_named}")  # a bare name: the one on PATH
  find_program(_tendril_named_path NAMES "${_tendril_named}" NO_CACHE)
  if(NOT _tendril_named_path)
    message(FATAL_ERROR "${_tendril_named} (TENDRIL_PYTHON or Python_EXECUTABLE): not found on PATH")
  endif()
  set(_tendril_named "${_tendril_named_path}")
endif()
if(_tendril_named AND NOT EXISTS "${_tendril_named}")
  message(FATAL_ERROR "${_tendril_named} (TENDRIL_PYTHON or Python_EXECUTABLE): no such file")
endif()
find_program(TENDRIL_PATH_PYTHON3 NAMES python3 NO_CACHE)
set(_tendril_py "")
foreach(candidate IN ITEMS ${_tendril_named} /usr/bin/python3 ${TENDRIL_PATH_PYTHON3})
  if(candidate AND EXISTS "${candidate}")
    execute_process(COMMAND "${candidate}" -c "import numpy, pybind11; print(pybind11.get_cmake_dir())"
                    RESULT_VARIABLE _rc OUTPUT_VARIABLE _cmakedir ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(_rc EQUAL 0)
      set(_tendril_py "${candidate}")
      break()
    endif()
  endif()
  if(_tendril_named AND candidate STREQUAL _tendril_named)
    message(FATAL_ERROR "${_tendril_named} (TENDRIL_PYTHON or Python_EXECUTABLE) cannot import numpy and pybind11")
  endif()
endforeach()
if(NOT _tendril_py)
  message(FATAL_ERROR "The Python module needs a python3 with numpy and pybind11 (Debian: python3-dev "
                      "python3-numpy python3-pybind11; scripts/setup.sh installs them), or -DTENDRIL_BUILD_PYTHON=OFF")
endif()
set(TENDRIL_CHOSEN_PYTHON "${_tendril_py}" CACHE INTERNAL "the interpreter chosen for the module")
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

# Where that interpreter looks for modules under CMAKE_INSTALL_PREFIX. Debian's python3 (its
# posix_local scheme) reads PREFIX/lib/python3/dist-packages for /usr and
# PREFIX/lib/pythonX.Y/dist-packages elsewhere (/usr/local); any other (a venv, pyenv) its
# sysconfig platlib for that prefix (lib/pythonX.Y/site-packages).
execute_process(COMMAND "${Python_EXECUTABLE}" -c [=[
import os, sys, sysconfig
prefix = sys.argv[1]
scheme = getattr(sysconfig, "get_default_scheme", getattr(sysconfig, "_get_default_scheme", lambda: "posix_prefix"))()
if scheme == "posix_local":
    print("lib/python3/dist-packages" if prefix == "/usr" else f"lib/python{sys.version_info[0]}.{sys.version_info[1]}/dist-packages")
else:
    print(os.path.relpath(sysconfig.get_path("platlib", scheme="posix_prefix", vars={"base": prefix, "platbase": prefix}), prefix))
]=] "${CMAKE_INSTALL_PREFIX}" OUTPUT_VARIABLE _default_pydir RESULT_VARIABLE _rc OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT _rc EQUAL 0 OR NOT _default_pydir)
  message(FATAL_ERROR "${Python_EXECUTABLE} could not say where its modules go under ${CMAKE_INSTALL_PREFIX}; "
                      "set -DTENDRIL_PYTHON_INSTALL_DIR")
endif()
# empty: that directory, recomputed on every configure (a new prefix or interpreter is followed)
set(TENDRIL_PYTHON_INSTALL_DIR "" CACHE STRING "where cmake --install puts the module, relative to the prefix (empty: the interpreter's)")
if(TENDRIL_PYTHON_INSTALL_DIR)
  set(_pydir "${TENDRIL_PYTHON_INSTALL_DIR}")
else()
  set(_pydir "${_default_pydir}")
endif()
set(TENDRIL_PYTHON_INSTALLED_DIR "${_pydir}" CACHE INTERNAL "the module's install directory in effect (tests/install)")
message(STATUS "Python module installs into PREFIX/${_pydir}")
install(TARGETS tendril_python LIBRARY DESTINATION ${_pydir})
install(FILES tendril.pyi DESTINATION ${_pydir})
