# One benchmark executable per file; each prints the baseline it compares against.
file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE tendril_engine benchmark::benchmark TBB::tbb CHOLMOD::CHOLMOD)
  target_compile_definitions(${name} PRIVATE TENDRIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(${name} PRIVATE -O3)
endforeach()
