# Writes OUTPUT, a C++ file defining BuiltInMigrations() from the SQL files in MIGRATIONS_DIR.
file(GLOB files "${MIGRATIONS_DIR}/*.sql")
list(SORT files)
set(body "")
foreach(file ${files})
  get_filename_component(name "${file}" NAME_WE)
  if(NOT name MATCHES "^([0-9][0-9][0-9][0-9])_(.+)$")
    message(FATAL_ERROR "${file}: migration files are named NNNN_name.sql")
  endif()
  math(EXPR version "${CMAKE_MATCH_1}")
  set(label "${CMAKE_MATCH_2}")
  file(READ "${file}" sql)
  string(FIND "${sql}" ")scalestudy_sql\"" clash)
  if(NOT clash EQUAL -1)
    message(FATAL_ERROR "${file}: contains the raw-string delimiter")
  endif()
  string(APPEND body "      {${version}, \"${label}\", R\"scalestudy_sql(${sql})scalestudy_sql\"},\n")
endforeach()
file(WRITE "${OUTPUT}.tmp"
  "// Generated from migrations/*.sql by server/store/embed_migrations.cmake. Do not edit.\n"
  "#include \"store/migrations.h\"\n\n"
  "namespace scalestudy::store {\n\n"
  "const std::vector<Migration>& BuiltInMigrations() {\n"
  "  static const std::vector<Migration> migrations = {\n${body}  };\n"
  "  return migrations;\n}\n\n}  // namespace scalestudy::store\n")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUTPUT}.tmp")
