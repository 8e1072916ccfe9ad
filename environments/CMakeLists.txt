add_library(environments
  src/canvas.cc
  src/cross_entropy_optimizer.cc
  src/driver.cc
  src/driver_set.cc
  src/fetch.cc
  src/renderers.cc
  src/set_files.cc
  src/video_writer.cc
)
target_include_directories(environments PUBLIC include)
target_link_libraries(environments PUBLIC learner)

# The tests keep the shipped protocols' generated sets in this folder (tests/server/test_server.h);
# a rebuilt generator empties it, so they are never read stale.
set(SCALESTUDY_TEST_SET_CACHE ${CMAKE_BINARY_DIR}/test_sets CACHE INTERNAL "")
add_custom_command(TARGET environments POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${SCALESTUDY_TEST_SET_CACHE}
  COMMENT "Emptying the tests' cache of generated trajectory sets")
