add_library(environments
  src/cross_entropy_optimizer.cc
  src/driver.cc
  src/driver_set.cc
  src/fetch.cc
  src/set_files.cc
)
target_include_directories(environments PUBLIC include)
target_link_libraries(environments PUBLIC learner)
