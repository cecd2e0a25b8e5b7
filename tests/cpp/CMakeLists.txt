file(GLOB STRIDEMAP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(stridemap_tests ${STRIDEMAP_TEST_SOURCES})
target_link_libraries(stridemap_tests PRIVATE stridemap_core GTest::gtest GTest::gtest_main)
include(GoogleTest)
# Each test runs as its own ctest test; the timeout is a safety net only (the
# simulations that could loop forever already run under a per-call deadline,
# see deadline.hpp).
gtest_discover_tests(stridemap_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
