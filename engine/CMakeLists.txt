# Mesh readers and writers: a library of their own (they know nothing of scenes or models).
file(GLOB TENDRIL_MESH_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mesh_io/*.cpp)
add_library(tendril_mesh_io STATIC ${TENDRIL_MESH_IO_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/error.cpp)
add_library(Tendril::mesh_io ALIAS tendril_mesh_io)
target_include_directories(tendril_mesh_io PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(tendril_mesh_io PRIVATE tendril_warnings ZLIB::ZLIB Gmsh::Gmsh)
target_compile_options(tendril_mesh_io PRIVATE $<$<CONFIG:Release>:-O2>)

# The model, the state, constraints, the step pipeline, tasks, scene loading and output.
file(GLOB_RECURSE TENDRIL_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER TENDRIL_ENGINE_SOURCES EXCLUDE REGEX "/(cli|mesh_io|api|server|render)/")
list(REMOVE_ITEM TENDRIL_ENGINE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/error.cpp)
add_library(tendril_engine STATIC ${TENDRIL_ENGINE_SOURCES})
add_library(Tendril::engine ALIAS tendril_engine)
target_include_directories(tendril_engine PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(tendril_engine PUBLIC tendril_mesh_io tendril_solvers tendril_kernels
                      PRIVATE tendril_warnings yaml-cpp nlohmann_json::nlohmann_json fmt::fmt
                              spdlog::spdlog Gmsh::Gmsh embree)  # embree: mesh obstacles' closest-point queries
target_compile_options(tendril_engine PRIVATE $<$<CONFIG:Release>:-O3>)

# The public C++ API (include/tendril/, namespace tendril::api): the one library an embedder
# links (Tendril::tendril); its headers include only Eigen and the standard library.
file(GLOB TENDRIL_API_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/api/*.cpp)
add_library(tendril_api STATIC ${TENDRIL_API_SOURCES})
add_library(Tendril::tendril ALIAS tendril_api)
target_include_directories(tendril_api PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_definitions(tendril_api INTERFACE EIGEN_MAX_ALIGN_BYTES=32)  # the ABI: top-level CMakeLists.txt
target_link_libraries(tendril_api PUBLIC Eigen3::Eigen
                      PRIVATE tendril_engine tendril_warnings nlohmann_json::nlohmann_json spdlog::spdlog TBB::tbb)
target_compile_options(tendril_api PRIVATE $<$<CONFIG:Release>:-O2>)

# The real-time control server (`tendril serve`): ZeroMQ, kept out of the engine so that the
# installed package's libraries do not need libzmq.
file(GLOB TENDRIL_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/server/*.cpp)
add_library(tendril_server STATIC ${TENDRIL_SERVER_SOURCES})
target_include_directories(tendril_server PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> ${TENDRIL_CPPZMQ_INCLUDE})
target_link_libraries(tendril_server PUBLIC tendril_engine PkgConfig::ZMQ
                      PRIVATE tendril_warnings nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_options(tendril_server PRIVATE $<$<CONFIG:Release>:-O2>)

# Pictures (`tendril render`): Embree 3 ray tracing and libpng, kept out of the engine like the server.
file(GLOB TENDRIL_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp)
add_library(tendril_render STATIC ${TENDRIL_RENDER_SOURCES})
target_include_directories(tendril_render PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(tendril_render PUBLIC tendril_engine embree PNG::PNG
                      PRIVATE tendril_warnings nlohmann_json::nlohmann_json TBB::tbb)
target_compile_options(tendril_render PRIVATE $<$<CONFIG:Release>:-O3>)

# The example client of the server (examples/server/client.cpp): cppzmq and nlohmann-json only.
add_executable(tendril_server_client ${PROJECT_SOURCE_DIR}/examples/server/client.cpp)
target_include_directories(tendril_server_client PRIVATE ${TENDRIL_CPPZMQ_INCLUDE})
target_link_libraries(tendril_server_client PRIVATE PkgConfig::ZMQ nlohmann_json::nlohmann_json tendril_warnings)

# The command-line tool. `tendril control` carries scripts/plot_control.py to write beside its outputs.
file(READ ${PROJECT_SOURCE_DIR}/scripts/plot_control.py TENDRIL_PLOT_CONTROL_PY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/plot_control.py)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/cli/plot_script.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/plot_script.hpp @ONLY)
file(GLOB TENDRIL_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(tendril_cli ${TENDRIL_CLI_SOURCES})
target_include_directories(tendril_cli PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
set_target_properties(tendril_cli PROPERTIES OUTPUT_NAME tendril RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(tendril_cli PRIVATE tendril_engine tendril_server tendril_render tendril_warnings fmt::fmt spdlog::spdlog
                      nlohmann_json::nlohmann_json)
if(MPI_C_FOUND)
  target_link_libraries(tendril_cli PRIVATE MPI::MPI_C)
  target_compile_definitions(tendril_cli PRIVATE TENDRIL_HAVE_MPI)
endif()
if(TARGET CLI11::CLI11)
  target_link_libraries(tendril_cli PRIVATE CLI11::CLI11)
endif()
