# Writes OUTPUT, a C++ file defining BuiltInMigrations(dialect) from the SQL files in
# MIGRATIONS_DIR (SQLite) and MIGRATIONS_DIR/postgresql (PostgreSQL): the same numbers and names
# in both folders, checked here.
function(embed_folder folder out_body out_labels)
  file(GLOB files "${folder}/*.sql")
  list(SORT files)
  set(body "")
  set(labels "")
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
    list(APPEND labels "${name}")
  endforeach()
  set(${out_body} "${body}" PARENT_SCOPE)
  set(${out_labels} "${labels}" PARENT_SCOPE)
endfunction()

embed_folder("${MIGRATIONS_DIR}" sqlite sqlite_labels)
embed_folder("${MIGRATIONS_DIR}/postgresql" postgres postgres_labels)
if(NOT sqlite_labels STREQUAL postgres_labels)
  message(FATAL_ERROR "migrations/ and migrations/postgresql/ must hold the same numbered files "
                      "(one per dialect): ${sqlite_labels} vs ${postgres_labels}")
endif()
file(WRITE "${OUTPUT}.tmp"
  "// Generated from migrations/*.sql and migrations/postgresql/*.sql by\n"
  "// server/store/embed_migrations.cmake. Do not edit.\n"
  "#include \"store/migrations.h\"\n\n"
  "namespace scalestudy::store {\n\n"
  "const std::vector<Migration>& BuiltInMigrations(Dialect dialect) {\n"
  "  static const std::vector<Migration> sqlite = {\n${sqlite}  };\n"
  "  static const std::vector<Migration> postgres = {\n${postgres}  };\n"
  "  return dialect == Dialect::kSqlite ? sqlite : postgres;\n}\n\n}  // namespace scalestudy::store\n")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUTPUT}.tmp")
