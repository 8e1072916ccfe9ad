# Writes OUTPUT, a C++ file defining EmbeddedCatalogs() from web/i18n/<language>.json (the
# participant pages' message catalogs, which the protocol parser's default texts come from too).
file(GLOB files "${CATALOG_DIR}/*.json")
list(SORT files)
set(body "")
foreach(file ${files})
  get_filename_component(language "${file}" NAME_WE)
  file(READ "${file}" text)
  string(FIND "${text}" ")scalestudy_i18n\"" clash)
  if(NOT clash EQUAL -1)
    message(FATAL_ERROR "${file}: contains the raw-string delimiter")
  endif()
  string(APPEND body "      {\"${language}\", R\"scalestudy_i18n(${text})scalestudy_i18n\"},\n")
endforeach()
file(WRITE "${OUTPUT}.tmp"
  "// Generated from web/i18n/*.json by server/study/embed_catalogs.cmake. Do not edit.\n"
  "#include \"study/message_catalog.h\"\n\n"
  "namespace scalestudy::study {\n\n"
  "const std::vector<std::pair<std::string_view, std::string_view>>& EmbeddedCatalogs() {\n"
  "  static const std::vector<std::pair<std::string_view, std::string_view>> catalogs = {\n"
  "${body}  };\n  return catalogs;\n}\n\n}  // namespace scalestudy::study\n")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUTPUT}.tmp")
