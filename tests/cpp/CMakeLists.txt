file(GLOB STRIDEMAP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The test-only hopper (tests/models/hopper) joins the derivative factory.
add_executable(stridemap_tests ${STRIDEMAP_TEST_SOURCES} ${PROJECT_SOURCE_DIR}/tests/models/hopper/hopper.cpp)
# interval.hpp of the generated models' support files (python/stridemap/symbolic) is
# header-only C++ and tested here.
target_include_directories(stridemap_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/models/hopper
                                                   ${PROJECT_SOURCE_DIR}/python/stridemap/symbolic)
target_link_libraries(stridemap_tests PRIVATE stridemap_core GTest::gtest GTest::gtest_main)
include(GoogleTest)
# Each test runs as its own ctest test; the timeout is a safety net only (the
# simulations that could loop forever already run under a per-call deadline,
# see deadline.hpp).
gtest_discover_tests(stridemap_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
