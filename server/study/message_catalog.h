// The participant pages' message catalogs (web/i18n/<language>.json, compiled into the server):
// every word the pages show that a protocol does not supply, per language, and the default
// texts a protocol may leave out (slider ends, soft-choice buttons, the rating). A protocol's
// top-level "language" picks one; the pages load the same file from /assets/i18n/.
#ifndef SERVER_STUDY_MESSAGE_CATALOG_H_
#define SERVER_STUDY_MESSAGE_CATALOG_H_

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace scalestudy::study {

// The language of a protocol that names none.
inline constexpr char kDefaultLanguage[] = "en";

// The languages there is a catalog for, sorted ("ar", "de", "en", "es", "zh-Hans").
std::vector<std::string> CatalogLanguages();
// Whether `language` has a catalog.
bool HasCatalog(std::string_view language);
// "rtl" or "ltr".
std::string TextDirection(std::string_view language);
// The catalog's text for `key` in `language` (a string, or for "protocol.rating_labels" the
// array); the English one when the language lacks it; null for an unknown key.
nlohmann::json CatalogText(std::string_view language, std::string_view key);

// Generated from web/i18n/*.json (embed_catalogs.cmake): (language, file text) pairs.
const std::vector<std::pair<std::string_view, std::string_view>>& EmbeddedCatalogs();

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_MESSAGE_CATALOG_H_
