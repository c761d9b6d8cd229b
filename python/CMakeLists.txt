# The Python package ir2l: the extension ir2l._core (nanobind) over the sim library's objects, and
# the package's Python sources copied beside it, so that build/<dir>/python is an importable tree:
#   PYTHONPATH=build/<dir>/python python -c "import ir2l"
# scikit-build-core (pyproject.toml) builds the same target for `pip install .`.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT nanobind_DIR AND NOT nanobind_ROOT)
  execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir OUTPUT_VARIABLE nanobind_ROOT
    OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE nb_rc ERROR_QUIET)
  if(NOT nb_rc EQUAL 0)
    message(FATAL_ERROR "IR2L_PYTHON: nanobind is not installed for ${Python_EXECUTABLE} "
      "(scripts/setup.sh installs it into .venv; configure with -DPython_EXECUTABLE=.venv/bin/python)")
  endif()
endif()
find_package(nanobind CONFIG REQUIRED)

set(IR2L_PY_PACKAGE ${CMAKE_CURRENT_BINARY_DIR}/ir2l)
nanobind_add_module(_core NB_STATIC NOSTRIP src/ir2l_module.cc)
target_link_libraries(_core PRIVATE ir2l_sim)
# the project's warning flags (-Wshadow -Wconversion -Werror, from ir2l_sim) are for our code, not
# for nanobind's and Python's headers
get_filename_component(nb_include ${nanobind_DIR}/../include ABSOLUTE)
target_include_directories(_core SYSTEM PRIVATE ${nb_include} ${Python_INCLUDE_DIRS})
set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${IR2L_PY_PACKAGE})

# the package's .py files beside the extension (copied when they change)
file(GLOB IR2L_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ir2l/*.py)
set(copied "")
foreach(src IN LISTS IR2L_PY_SOURCES)
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${IR2L_PY_PACKAGE}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${IR2L_PY_PACKAGE}/${name} DEPENDS ${src} VERBATIM)
  list(APPEND copied ${IR2L_PY_PACKAGE}/${name})
endforeach()
add_custom_target(ir2l_python_sources ALL DEPENDS ${copied})
add_dependencies(_core ir2l_python_sources)

if(SKBUILD)
  install(TARGETS _core LIBRARY DESTINATION ir2l)
endif()
