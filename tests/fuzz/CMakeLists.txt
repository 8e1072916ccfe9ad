# Fuzz targets (tests/fuzz/*_fuzzer.cc). Every build replays the committed seed corpus and the
# regressions (inputs that once crashed) through each target as a ctest, with any compiler; with
# -DSCALESTUDY_FUZZ=ON (clang) the libFuzzer executables are built too, for scripts/fuzz.
set(SCALESTUDY_FUZZ_TARGETS protocol features_csv request)
set(protocol_fuzz_libraries scalestudy_study)
set(features_csv_fuzz_libraries learner)
set(request_fuzz_libraries scalestudy_study scalestudy_request_limits)

foreach(target IN LISTS SCALESTUDY_FUZZ_TARGETS)
  add_executable(${target}_fuzz_replay replay_main.cc ${target}_fuzzer.cc)
  target_link_libraries(${target}_fuzz_replay PRIVATE ${${target}_fuzz_libraries})
  target_compile_definitions(${target}_fuzz_replay PRIVATE SCALESTUDY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(SCALESTUDY_BUILD_TESTS)
    add_test(NAME fuzz.${target}_corpus_and_regressions
      COMMAND ${target}_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}
              ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
  endif()
  if(SCALESTUDY_FUZZ)
    add_executable(${target}_fuzzer ${target}_fuzzer.cc)
    target_link_libraries(${target}_fuzzer PRIVATE ${${target}_fuzz_libraries})
    target_compile_definitions(${target}_fuzzer PRIVATE SCALESTUDY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_compile_options(${target}_fuzzer PRIVATE ${SCALESTUDY_FUZZ_COVERAGE})
    target_link_options(${target}_fuzzer PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
