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
