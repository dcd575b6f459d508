# Element math only: depends on Eigen and TBB, nothing above.
file(GLOB TENDRIL_KERNEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(tendril_kernels STATIC ${TENDRIL_KERNEL_SOURCES})
add_library(Tendril::kernels ALIAS tendril_kernels)
target_include_directories(tendril_kernels PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(tendril_kernels PUBLIC Eigen3::Eigen TBB::tbb PRIVATE tendril_warnings)
target_compile_options(tendril_kernels PRIVATE $<$<CONFIG:Release>:-O3>)
