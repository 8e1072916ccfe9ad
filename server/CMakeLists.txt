# Storage: SQLite, schema from the numbered files in migrations/ compiled into the binary.
find_package(SQLite3 REQUIRED)
file(GLOB SCALESTUDY_MIGRATIONS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/migrations/*.sql
  ${PROJECT_SOURCE_DIR}/migrations/postgresql/*.sql)
set(SCALESTUDY_EMBEDDED_MIGRATIONS ${CMAKE_CURRENT_BINARY_DIR}/embedded_migrations.cc)
# The list of files, rewritten only when it changes: a removed or renamed migration re-embeds too
# (a file's removal leaves the other dependencies older than the output).
set(SCALESTUDY_MIGRATION_LIST ${CMAKE_CURRENT_BINARY_DIR}/migration_files.txt)
set(listed "")
if(EXISTS ${SCALESTUDY_MIGRATION_LIST})
  file(READ ${SCALESTUDY_MIGRATION_LIST} listed)
endif()
if(NOT listed STREQUAL "${SCALESTUDY_MIGRATIONS}")
  file(WRITE ${SCALESTUDY_MIGRATION_LIST} "${SCALESTUDY_MIGRATIONS}")
endif()
add_custom_command(
  OUTPUT ${SCALESTUDY_EMBEDDED_MIGRATIONS}
  COMMAND ${CMAKE_COMMAND} -DMIGRATIONS_DIR=${PROJECT_SOURCE_DIR}/migrations
          -DOUTPUT=${SCALESTUDY_EMBEDDED_MIGRATIONS} -P ${CMAKE_CURRENT_SOURCE_DIR}/store/embed_migrations.cmake
  DEPENDS ${SCALESTUDY_MIGRATIONS} ${SCALESTUDY_MIGRATION_LIST}
          ${CMAKE_CURRENT_SOURCE_DIR}/store/embed_migrations.cmake
  COMMENT "Embedding migrations/*.sql")
# Each library exposes only its own folder: its headers are found as "<folder>/name.h" through an
# include root of its own in the build tree that holds one link, <folder> -> server/<folder> (or,
# with HEADERS, a folder of links to just those headers). So an include that crosses the layering
# (the store including the engine) finds no file, unless the target links that folder's library.
function(scalestudy_expose target folder)
  cmake_parse_arguments(PARSE_ARGV 2 EXPOSE "" "" HEADERS)
  set(root ${CMAKE_CURRENT_BINARY_DIR}/include/${target})
  file(REMOVE_RECURSE ${root})
  if(EXPOSE_HEADERS)
    file(MAKE_DIRECTORY ${root}/${folder})
    foreach(header IN LISTS EXPOSE_HEADERS)
      file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/${header} ${root}/${folder}/${header}
           SYMBOLIC)
    endforeach()
  else()
    file(MAKE_DIRECTORY ${root})
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${folder} ${root}/${folder} SYMBOLIC)
  endif()
  target_include_directories(${target} PUBLIC ${root})
endfunction()

# The study's vocabulary (vocabulary/vocabulary.h): the words the store's rows and the study share.
add_library(scalestudy_vocabulary vocabulary/vocabulary.cc vocabulary/step_kind.cc)
scalestudy_expose(scalestudy_vocabulary vocabulary)
target_compile_options(scalestudy_vocabulary PRIVATE ${SCALESTUDY_FUZZ_COVERAGE})
target_link_libraries(scalestudy_vocabulary PUBLIC base)

# One store, two backends: SQLite (embedded, the default) and PostgreSQL through libpq (replicas).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
add_library(scalestudy_store store/database.cc store/sql_dialect.cc store/sqlite_database.cc
  store/postgres_database.cc store/migrations.cc store/connection_pool.cc
  store/participant_store.cc store/posterior_store.cc store/admin_store.cc store/account_store.cc
  store/protocol_version_store.cc
  store/study_export.cc store/step_table.cc store/study_results.cc store/study_copy.cc
  ${SCALESTUDY_EMBEDDED_MIGRATIONS})
scalestudy_expose(scalestudy_store store)
target_link_libraries(scalestudy_store PUBLIC base scalestudy_vocabulary SQLite::SQLite3
  PRIVATE PkgConfig::LIBPQ)

# Video clips for the web: probing (ffprobe), checking and preparing (ffmpeg) a study's clips.
add_library(scalestudy_media media/subprocess.cc media/clip_probe.cc media/clip_check.cc
  media/clip_preparation.cc)
scalestudy_expose(scalestudy_media media)
target_link_libraries(scalestudy_media PUBLIC base nlohmann_json::nlohmann_json Threads::Threads)

# The pages' message catalogs (web/i18n/*.json), compiled in for the protocol's default texts.
file(GLOB SCALESTUDY_CATALOGS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/web/i18n/*.json)
set(SCALESTUDY_EMBEDDED_CATALOGS ${CMAKE_CURRENT_BINARY_DIR}/embedded_catalogs.cc)
add_custom_command(
  OUTPUT ${SCALESTUDY_EMBEDDED_CATALOGS}
  COMMAND ${CMAKE_COMMAND} -DCATALOG_DIR=${PROJECT_SOURCE_DIR}/web/i18n
          -DOUTPUT=${SCALESTUDY_EMBEDDED_CATALOGS} -P ${CMAKE_CURRENT_SOURCE_DIR}/study/embed_catalogs.cmake
  DEPENDS ${SCALESTUDY_CATALOGS} ${CMAKE_CURRENT_SOURCE_DIR}/study/embed_catalogs.cmake
  COMMENT "Embedding web/i18n/*.json")

# The study: protocols, step plans, tokens and the engine. No HTTP.
add_library(scalestudy_study study/protocol.cc study/analysis_plan.cc study/message_catalog.cc ${SCALESTUDY_EMBEDDED_CATALOGS}
  study/step_plan.cc study/token.cc
  study/server_secret.cc study/study_learner.cc study/responses.cc study/client_events.cc study/utc_time.cc
  study/admin_auth.cc study/passwords.cc study/accounts.cc study/study_context.cc study/protocol_versions.cc study/session.cc study/registration.cc
  study/step_views.cc study/engine.cc study/study_files.cc
  # One step type per kind (steps/step_type.h), registered in steps/step_types.cc.
  study/steps/step_types.cc study/steps/consent_step.cc study/steps/instructions_step.cc
  study/steps/quiz_step.cc study/steps/form_step.cc study/steps/query_step.cc study/steps/query_tables.cc
  study/steps/attention_check_step.cc
  study/steps/practice_step.cc
  study/steps/rating_step.cc study/steps/complete_step.cc)
scalestudy_expose(scalestudy_study study)
target_compile_options(scalestudy_study PRIVATE ${SCALESTUDY_FUZZ_COVERAGE})
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
# Experimenters' passwords: argon2id from libsodium (Debian libsodium-dev).
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
target_link_libraries(scalestudy_study PUBLIC learner scalestudy_vocabulary scalestudy_store scalestudy_media nlohmann_json::nlohmann_json
  Threads::Threads PRIVATE OpenSSL::Crypto PkgConfig::SODIUM)

# Export formats (CSV, wide table, JSON) for experimenters.
add_library(scalestudy_export export/table_formats.cc export/codebook.cc)
scalestudy_expose(scalestudy_export export)
target_link_libraries(scalestudy_export PUBLIC scalestudy_store nlohmann_json::nlohmann_json)

# The paper's analysis (section 6): measures, statistics (Boost.Math), figures and report.
add_library(scalestudy_analysis analysis/statistics.cc analysis/study_measures.cc analysis/exclusions.cc analysis/preregistration_check.cc
  analysis/study_analysis.cc analysis/bar_chart_svg.cc analysis/analysis_report.cc
  analysis/sigma_fit.cc analysis/mixed_validation.cc)
scalestudy_expose(scalestudy_analysis analysis)
target_link_libraries(scalestudy_analysis PUBLIC scalestudy_study scalestudy_store Boost::headers
  nlohmann_json::nlohmann_json)

# The experimenters' dashboard data (HTTP-independent, like the engine).
add_library(scalestudy_admin admin/dashboard.cc)
scalestudy_expose(scalestudy_admin admin)
target_link_libraries(scalestudy_admin PUBLIC scalestudy_study scalestudy_analysis)

# The bots: participants played through the HTTP API as the pages use it, on cpp-httplib's client
# (from Debian, a compiled library: its pkg-config flags must be used). They know the learner's
# simulated user and the API's JSON, nothing of the server's code.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)  # the tests use it too
add_library(scalestudy_bot bot/study_bot.cc)
scalestudy_expose(scalestudy_bot bot)
target_link_libraries(scalestudy_bot PUBLIC base learner PRIVATE nlohmann_json::nlohmann_json
  Threads::Threads PkgConfig::HTTPLIB)

# HTTP: the server on Boost.Beast / Boost.Asio (header-only).
# The request limits (body sizes, JSON depth, rate limits) alone, for the request fuzzer.
add_library(scalestudy_request_limits http/request_limits.cc)
scalestudy_expose(scalestudy_request_limits http HEADERS request_limits.h)
target_compile_options(scalestudy_request_limits PRIVATE ${SCALESTUDY_FUZZ_COVERAGE})
add_library(scalestudy_http http/byte_range.cc http/form_body.cc
  http/message.cc http/router.cc http/body_budget.cc http/http_server.cc http/api_error.cc
  http/static_files.cc http/study_catalog.cc http/study_server.cc)
scalestudy_expose(scalestudy_http http)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports a false -Wmaybe-uninitialized inside libstdc++'s <regex> (GCC bug 105562),
  # depending on what is inlined with it; the router is the only file that builds regexes.
  set_source_files_properties(http/router.cc PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized
                              SKIP_UNITY_BUILD_INCLUSION ON)
endif()
target_link_libraries(scalestudy_http PUBLIC scalestudy_study scalestudy_request_limits
  scalestudy_export scalestudy_admin Boost::headers Threads::Threads)

# Command-line application: subcommands wiring the learner, environments and the store.
add_library(scalestudy_cli
  cli/check_protocol_command.cc
  cli/media_command.cc
  cli/envs_command.cc
  cli/migrate_command.cc
  cli/render_command.cc
  cli/simulate_command.cc
  cli/simulation_experiment.cc
  cli/protocol_simulation.cc
  cli/protocol_simulation_report.cc
  cli/preregistration.cc
  cli/simulate_protocol_command.cc
  cli/serve_command.cc
  cli/serve_options.cc
  cli/studies_folder.cc
  cli/accounts_command.cc
  cli/bot_command.cc
  cli/export_command.cc
  cli/analyze_command.cc
  cli/backup_command.cc
  cli/copy_db_command.cc
)
target_compile_definitions(scalestudy_cli PRIVATE SCALESTUDY_WEB_DIR="${PROJECT_SOURCE_DIR}/web")
scalestudy_expose(scalestudy_cli cli)
target_link_libraries(scalestudy_cli PUBLIC learner environments scalestudy_store scalestudy_study scalestudy_http scalestudy_export scalestudy_analysis scalestudy_bot Boost::program_options nlohmann_json::nlohmann_json
  Threads::Threads)

add_executable(scalestudy cli/main.cc)
target_link_libraries(scalestudy PRIVATE scalestudy_cli)

# `cmake --install`: the executable, the pages (serve --web PREFIX/share/scalestudy/web) and the
# shipped protocols (docker/).
include(GNUInstallDirs)
install(TARGETS scalestudy RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/ DESTINATION ${CMAKE_INSTALL_DATADIR}/scalestudy/web)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/study_protocols/
        DESTINATION ${CMAKE_INSTALL_DATADIR}/scalestudy/study_protocols)
