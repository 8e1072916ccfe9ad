# Command-line application: subcommands wiring the learner (and later the study server).
add_library(scalestudy_cli
  cli/envs_command.cc
  cli/render_command.cc
  cli/simulate_command.cc
  cli/simulation_experiment.cc
)
target_include_directories(scalestudy_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(scalestudy_cli PUBLIC learner environments Boost::program_options nlohmann_json::nlohmann_json
  Threads::Threads)

add_executable(scalestudy cli/main.cc)
target_link_libraries(scalestudy PRIVATE scalestudy_cli)
