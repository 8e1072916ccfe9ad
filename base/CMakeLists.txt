# Status codes shared by the learner, the store and the server (no other dependency).
add_library(base src/status.cc)
target_include_directories(base PUBLIC include)
