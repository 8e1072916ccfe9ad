#include "study/message_catalog.h"

#include <map>

namespace scalestudy::study {
namespace {

const std::map<std::string, nlohmann::json, std::less<>>& Catalogs() {
  static const auto* catalogs = [] {
    auto* parsed = new std::map<std::string, nlohmann::json, std::less<>>;
    for (const auto& [language, text] : EmbeddedCatalogs())
      (*parsed)[std::string(language)] = nlohmann::json::parse(text);  // checked by a test
    return parsed;
  }();
  return *catalogs;
}

}  // namespace

std::vector<std::string> CatalogLanguages() {
  std::vector<std::string> languages;
  for (const auto& [language, unused] : Catalogs()) languages.push_back(language);
  return languages;
}

bool HasCatalog(std::string_view language) { return Catalogs().count(language) > 0; }

std::string TextDirection(std::string_view language) {
  const nlohmann::json direction = CatalogText(language, "_dir");
  return direction.is_string() ? direction.get<std::string>() : "ltr";
}

nlohmann::json CatalogText(std::string_view language, std::string_view key) {
  for (std::string_view in : {language, std::string_view(kDefaultLanguage)}) {
    auto catalog = Catalogs().find(in);
    if (catalog == Catalogs().end()) continue;
    auto text = catalog->second.find(key);
    if (text != catalog->second.end()) return *text;
  }
  return nullptr;
}

}  // namespace scalestudy::study
