add_library(learner
  src/alpha_prior.cc
  src/example_set.cc
  src/feature_scaling.cc
  src/feedback_model.cc
  src/information_gain_kernel.cc
  src/learning_run.cc
  src/metrics.cc
  src/probability_table.cc
  src/posterior.cc
  src/query_selection.cc
  src/rng.cc
  src/sigma_prior.cc
  src/simulated_user.cc
  src/slider_scale.cc
  src/trajectory_set.cc
)
target_include_directories(learner PUBLIC include PRIVATE src)
target_link_libraries(learner PUBLIC base Eigen3::Eigen)
# The features CSV reader is fuzzed (tests/fuzz): libFuzzer's coverage for it alone, not for the
# kernels (CMakeLists.txt, SCALESTUDY_FUZZ_COVERAGE).
if(SCALESTUDY_FUZZ)
  set_source_files_properties(src/trajectory_set.cc PROPERTIES
    COMPILE_OPTIONS "${SCALESTUDY_FUZZ_COVERAGE}" SKIP_UNITY_BUILD_INCLUSION ON)
endif()
