# io: the project's only HDF5 user. A thin RAII wrapper over the HDF5 C API (h5.h) and the rollout
# file writer (one writer thread fed by a bounded queue) and reader built on it.
# FindHDF5 test-compiles a C program: the project is CXX-only, so enable C here
enable_language(C)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)
file(GLOB ir2l_io_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ir2l_io ${ir2l_io_sources})
target_include_directories(ir2l_io PUBLIC ${PROJECT_SOURCE_DIR})
# HDF5's headers are SYSTEM includes: the project's -Werror set does not apply to them
target_include_directories(ir2l_io SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_compile_definitions(ir2l_io PUBLIC ${HDF5_C_DEFINITIONS} ${HDF5_DEFINITIONS})
target_link_libraries(ir2l_io PUBLIC ir2l_sim ${HDF5_C_LIBRARIES} Threads::Threads nlohmann_json::nlohmann_json)
