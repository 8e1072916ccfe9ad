include(GoogleTest)

add_executable(learner_tests
  learner/feature_scaling_test.cc
  learner/feedback_model_test.cc
  learner/information_gain_test.cc
  learner/learned_sigma_test.cc
  learner/learning_test.cc
  learner/max_regret_test.cc
  learner/metrics_test.cc
  learner/posterior_test.cc
  learner/resample_move_test.cc
  learner/rng_test.cc
  learner/simulated_user_test.cc
  learner/slider_scale_test.cc
  learner/trajectory_set_test.cc
)
target_link_libraries(learner_tests PRIVATE learner GTest::gtest_main)
target_include_directories(learner_tests PRIVATE ${PROJECT_SOURCE_DIR}/learner/src)  # internal kernels
target_compile_definitions(learner_tests PRIVATE
  SCALESTUDY_REFERENCE_DIR="${PROJECT_SOURCE_DIR}/../shared/reference/original_code_data")
gtest_discover_tests(learner_tests DISCOVERY_TIMEOUT 60)

# The learner's hot path counted for heap allocations: its own executable (it replaces malloc),
# not under the sanitizers (which replace malloc themselves).
if(NOT SCALESTUDY_SANITIZE AND NOT SCALESTUDY_TSAN AND NOT SCALESTUDY_FUZZ)
  add_executable(allocation_tests learner/no_allocation_test.cc)
  target_link_libraries(allocation_tests PRIVATE learner GTest::gtest_main)
  gtest_discover_tests(allocation_tests DISCOVERY_TIMEOUT 60)
endif()

add_executable(cli_tests cli/simulation_experiment_test.cc)
target_link_libraries(cli_tests PRIVATE scalestudy_cli GTest::gtest_main)
gtest_discover_tests(cli_tests DISCOVERY_TIMEOUT 60)

# Tests of the executable as a user runs it: a CMake script per test, given the binary and a
# fresh output folder.
function(scalestudy_cli_test name script)
  add_test(NAME cli.${name}
    COMMAND ${CMAKE_COMMAND} -DSCALESTUDY=$<TARGET_FILE:scalestudy>
            -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}/${name}_out -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/${script})
endfunction()

scalestudy_cli_test(simulate_writes_json_and_csv simulate_cli_test.cmake)

# The benchmarks still run (tiny sizes; timings are reported in issue notes, not asserted).
if(SCALESTUDY_BUILD_BENCHMARKS)
  add_test(NAME bench.smoke COMMAND learner_benchmark --benchmark_filter=MaxRegret/200|PosteriorUpdate/10
           --benchmark_min_time=0.001 --benchmark_repetitions=1)
endif()

add_executable(environments_tests environments/driver_test.cc environments/fetch_test.cc
  environments/render_test.cc)
target_link_libraries(environments_tests PRIVATE environments GTest::gtest_main)
gtest_discover_tests(environments_tests DISCOVERY_TIMEOUT 60)

scalestudy_cli_test(envs_generate_and_render envs_cli_test.cmake)

# The store on both backends (PostgreSQL when SCALESTUDY_TEST_POSTGRES names a server).
add_executable(store_tests server/store_test.cc server/schema_equality_test.cc)
# scalestudy_study for the step kinds' own tables (study::StepTables), which copy-db copies too.
target_link_libraries(store_tests PRIVATE scalestudy_store scalestudy_study GTest::gtest_main)
gtest_discover_tests(store_tests DISCOVERY_TIMEOUT 60)

scalestudy_cli_test(migrate migrate_cli_test.cmake)

# The study without HTTP: protocols, plans, tokens, responses, the vocabulary, the status codes,
# and the engine itself (engine_harness.h: a temporary database, no server).
add_executable(study_tests server/protocol_test.cc server/step_plan_test.cc server/token_test.cc
  server/responses_test.cc server/vocabulary_test.cc base/status_test.cc server/engine_test.cc
  server/practice_step_test.cc)
target_link_libraries(study_tests PRIVATE scalestudy_study environments GTest::gtest_main)
target_compile_definitions(study_tests PRIVATE SCALESTUDY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SCALESTUDY_TEST_SET_CACHE="${SCALESTUDY_TEST_SET_CACHE}")
gtest_discover_tests(study_tests DISCOVERY_TIMEOUT 60)

# Every shipped protocol passes the command experimenters use (the file itself: their trajectory
# sets are made by scripts/demo or the operations guide, not in a fresh checkout).
file(GLOB SCALESTUDY_SHIPPED_PROTOCOLS ${PROJECT_SOURCE_DIR}/study_protocols/*.json)
add_test(NAME cli.check_shipped_protocols
  COMMAND scalestudy check-protocol --protocol-only ${SCALESTUDY_SHIPPED_PROTOCOLS})
# check-protocol with an experimenter's own robot: serve's checks, the warnings.
add_test(NAME cli.check_protocol_runs_serve_checks
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_protocol_cli_test.sh $<TARGET_FILE:scalestudy>
          ${CMAKE_CURRENT_BINARY_DIR}/check_protocol_cli_out)

# The server end to end: real HTTP on loopback, temporary databases, bots.
add_executable(api_tests server/api_test.cc server/byte_range_test.cc server/export_test.cc
  server/http_layer_test.cc
  server/analysis_test.cc server/security_test.cc server/backup_test.cc
  server/admin_test.cc server/durability_test.cc server/storage_error_test.cc
  server/answer_floor_test.cc server/registration_test.cc server/reproducibility_test.cc
  server/client_events_test.cc server/sigma_fit_test.cc server/learned_sigma_study_test.cc
  server/prior_block_study_test.cc server/between_subjects_study_test.cc
  server/protocol_simulation_test.cc server/postgres_study_test.cc server/many_studies_test.cc
  server/protocol_versions_test.cc server/media_test.cc server/analysis_plan_test.cc
  server/prolific_lifecycle_test.cc)
target_link_libraries(api_tests PRIVATE scalestudy_http scalestudy_cli scalestudy_bot environments
  PkgConfig::HTTPLIB GTest::gtest_main)
# The largest test target in batches of 8, not 16: ninja (1.11, Debian 12) does not schedule by
# the longest path, and one 16-file batch compiled last left a core idle for ~40 s of each build.
set_target_properties(api_tests PROPERTIES UNITY_BUILD_BATCH_SIZE 8)
# The heavy headers every server test includes, parsed once (Eigen before httplib.h: the latter's
# <resolv.h> defines _res, a name inside Eigen).
target_precompile_headers(api_tests PRIVATE <Eigen/Dense> <nlohmann/json.hpp> <gtest/gtest.h>
  <httplib.h>)
target_compile_definitions(api_tests PRIVATE SCALESTUDY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SCALESTUDY_TEST_SET_CACHE="${SCALESTUDY_TEST_SET_CACHE}")
gtest_discover_tests(api_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

add_test(NAME cli.simulate_protocol_files_signals_and_scratch
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/simulate_protocol_cli_test.sh
          $<TARGET_FILE:scalestudy> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/simulate_protocol_cli_out)

add_test(NAME cli.serve_bot_and_shutdown
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/serve_cli_test.sh $<TARGET_FILE:scalestudy>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/serve_cli_out)

# The participant pages in headless Chromium through chromedriver (Debian packages). Off in the
# sanitizer stage of scripts/test: most of their time is the browser's, not the server's.
if(SCALESTUDY_BROWSER_TESTS)
  add_executable(browser_tests web/browser_test.cc web/participant_pages_test.cc
    web/languages_test.cc web/keyboard_test.cc web/axe_test.cc)
  target_link_libraries(browser_tests PRIVATE scalestudy_http scalestudy_analysis scalestudy_bot
    environments PkgConfig::HTTPLIB GTest::gtest_main)
  target_compile_definitions(browser_tests PRIVATE SCALESTUDY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SCALESTUDY_TEST_SET_CACHE="${SCALESTUDY_TEST_SET_CACHE}"
    SCALESTUDY_SCREENSHOT_DIR="${CMAKE_BINARY_DIR}/screenshots")
  gtest_discover_tests(browser_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()

# Reliability: the real executable killed with SIGKILL under load, a full disk, and hostile
# clients (limits, memory, idle and slow connections).
add_executable(reliability_tests reliability/crash_test.cc reliability/hostile_clients_test.cc
  reliability/replicas_test.cc)
target_link_libraries(reliability_tests PRIVATE scalestudy_http scalestudy_bot environments
  PkgConfig::HTTPLIB GTest::gtest_main)
target_compile_definitions(reliability_tests PRIVATE SCALESTUDY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SCALESTUDY_TEST_SET_CACHE="${SCALESTUDY_TEST_SET_CACHE}"
  SCALESTUDY_BINARY="$<TARGET_FILE:scalestudy>")
add_dependencies(reliability_tests scalestudy)
# The test that restarts the shared PostgreSQL server (SCALESTUDY_TEST_POSTGRES_RESTART) runs
# alone: any test on that server meanwhile would meet the restart (a replica that cannot start).
gtest_discover_tests(reliability_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-*PostgresRestart*"
  PROPERTIES TIMEOUT 900)
gtest_discover_tests(reliability_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "*PostgresRestart*"
  PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)

# Layers the build enforces: a file of a library sees only the folders of the libraries it links.
# Each probe includes a header of a layer above its library; building it must fail on that header
# (not for any other reason). Not part of `all`: built only by these tests.
function(scalestudy_layering_probe name library source missing)
  add_library(layering_probe_${name} OBJECT EXCLUDE_FROM_ALL layering/${source})
  target_link_libraries(layering_probe_${name} PRIVATE ${library})
  add_test(NAME layering.${name}
    COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target layering_probe_${name})
  # GCC: "study/engine.h: No such file or directory"; clang: "'study/engine.h' file not found".
  set_tests_properties(layering.${name} PROPERTIES
    PASS_REGULAR_EXPRESSION "${missing}(: No such file or directory|' file not found)"
    RESOURCE_LOCK ninja)
endfunction()
scalestudy_layering_probe(the_store_cannot_include_the_engine scalestudy_store
  store_includes_engine.cc "study/engine\\.h")
scalestudy_layering_probe(the_engine_cannot_include_http scalestudy_study study_includes_http.cc
  "http/study_server\\.h")

# Fuzz targets: the seed corpus and regressions replayed in every build (fuzz/CMakeLists.txt).
add_subdirectory(fuzz)
