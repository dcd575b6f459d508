# libFuzzer targets (TENDRIL_FUZZ=ON, with clang and TENDRIL_SANITIZE=ON): one per mesh reader
# one for scene loading and one for the control server's protocol. fuzz/run.sh runs them; docs/hardening.md explains how.
set(TENDRIL_FUZZ_TARGETS msh vtk_legacy vtk_xml gid stl scene server)

# Coverage feedback from the code under fuzzing only: the mesh readers, the scene loader and the
# server's session.
target_compile_options(tendril_mesh_io PRIVATE -fsanitize=fuzzer-no-link)
target_compile_options(tendril_server PRIVATE -fsanitize=fuzzer-no-link)
file(GLOB TENDRIL_SCENE_SOURCES ${PROJECT_SOURCE_DIR}/engine/scene/*.cpp)
set_property(SOURCE ${TENDRIL_SCENE_SOURCES} DIRECTORY ${PROJECT_SOURCE_DIR}/engine
             APPEND PROPERTY COMPILE_OPTIONS -fsanitize=fuzzer-no-link)

foreach(t ${TENDRIL_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${t} PRIVATE tendril_mesh_io tendril_warnings)
endforeach()
target_link_libraries(fuzz_scene PRIVATE tendril_engine)
target_compile_definitions(fuzz_scene PRIVATE TENDRIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(fuzz_server PRIVATE tendril_server tendril_engine nlohmann_json::nlohmann_json)
target_compile_definitions(fuzz_server PRIVATE TENDRIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Writes the VTK XML seeds with the tests' reference writer.
add_executable(make_vtu_seeds make_vtu_seeds.cpp)
target_include_directories(make_vtu_seeds PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(make_vtu_seeds PRIVATE tendril_mesh_io ZLIB::ZLIB tendril_warnings)

if(TENDRIL_BUILD_TESTS)
  # The seed corpus is built at test time from the bundled files, then every seed must pass
  # through its target (no fuzzing: -runs=0 runs the corpus once).
  set(seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds)
  add_test(NAME FuzzCorpus COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/make_corpus.sh ${seeds} $<TARGET_FILE:make_vtu_seeds>)
  set_tests_properties(FuzzCorpus PROPERTIES FIXTURES_SETUP fuzz_corpus TIMEOUT 120)
  foreach(t ${TENDRIL_FUZZ_TARGETS})
    add_test(NAME FuzzSeeds.${t} COMMAND fuzz_${t} -runs=0 -timeout=10 ${seeds}/${t})
    set_tests_properties(FuzzSeeds.${t} PROPERTIES FIXTURES_REQUIRED fuzz_corpus TIMEOUT 300)
  endforeach()
endif()
