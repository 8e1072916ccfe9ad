// The protocol file's reader: a JSON value with its path, so that every parser of a protocol
// fragment (protocol.cc, analysis_plan.cc) says where an error is ("$.blocks[1].feedback: ...").
// Internal to the protocol's parsers.
#ifndef SERVER_STUDY_PROTOCOL_NODE_H_
#define SERVER_STUDY_PROTOCOL_NODE_H_

#include <algorithm>
#include <cctype>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "base/status.h"

namespace scalestudy::study::protocol_parsing {

using base::Status;
using nlohmann::json;

// A JSON value with its path, for reading with errors that say where and what.
class Node {
 public:
  // `warnings` collects what is valid but probably wrong (Protocol::warnings); shared by every
  // node of the document.
  Node(const json& value, std::string path, std::vector<std::string>* warnings)
      : value_(value), path_(std::move(path)), warnings_(warnings) {}

  const std::string& path() const { return path_; }
  const json& value() const { return value_; }
  bool Has(const std::string& key) const { return value_.is_object() && value_.contains(key); }
  Node operator[](const std::string& key) const {
    return Node(value_.at(key), path_ + "." + key, warnings_);
  }
  Node At(size_t i) const {
    return Node(value_.at(i), path_ + "[" + std::to_string(i) + "]", warnings_);
  }

  Status Error(const std::string& what) const { return Status::Error(path_ + ": " + what); }

  Status ExpectObject() const {
    return value_.is_object() ? Status::Ok() : Error("expected an object {...}");
  }
  Status ExpectArray() const {
    return value_.is_array() ? Status::Ok() : Error("expected an array [...]");
  }

  // Rejects keys that are not in `known` (a typo must not be silently ignored).
  template <typename Names = std::initializer_list<const char*>>
  Status OnlyKeys(const Names& known) const {
    for (const auto& [key, _] : value_.items()) {
      bool found = false;
      for (const char* k : known) found |= key == k;
      if (!found) {
        std::string list;
        for (const char* k : known) list += std::string(list.empty() ? "" : ", ") + k;
        return Error("unknown field '" + key + "' (known: " + list + ")");
      }
    }
    return Status::Ok();
  }

  Status Read(std::string& out, const std::string& key, bool required) const {
    if (!Has(key))
      return required ? Error("missing required field '" + key + "' (a string)") : Status::Ok();
    const Node n = (*this)[key];
    if (!n.value_.is_string()) return n.Error("expected a string");
    out = n.value_.get<std::string>();
    if (required && out.empty()) return n.Error("must not be empty");
    return Status::Ok();
  }
  Status Read(double& out, const std::string& key, bool required) const {
    return ReadScalar(out, key, required, "a number", &json::is_number);
  }
  Status Read(int& out, const std::string& key, bool required) const {
    return ReadScalar(out, key, required, "an integer", &json::is_number_integer);
  }
  Status Read(bool& out, const std::string& key) const {
    if (!Has(key)) return Status::Ok();
    const Node n = (*this)[key];
    if (!n.value_.is_boolean()) return n.Error("expected true or false");
    out = n.value_.get<bool>();
    return Status::Ok();
  }
  // A word of the vocabulary (vocabulary/vocabulary.h), read with its Parse function.
  template <typename Enum, typename Parse>
  Status ReadWord(Enum& out, const std::string& key, bool required, Parse parse) const {
    std::string word;
    if (Status s = Read(word, key, required); !s.ok() || !Has(key)) return s;
    auto value = parse(word);
    if (!value.ok()) return (*this)[key].Error(value.status().message());
    out = *value;
    return Status::Ok();
  }
  // Text the participant reads: as Read, and it names the videos' positions only with the
  // placeholders {A} and {B}, which the page renders for the layout shown ("A (left)" side by
  // side, "A (top)" stacked on a phone).
  Status ReadText(std::string& out, const std::string& key, bool required) const {
    if (Status s = Read(out, key, required); !s.ok() || !Has(key)) return s;
    return (*this)[key].CheckPlaceholders(out);
  }
  Status ReadTexts(std::vector<std::string>& out, const std::string& key, bool required) const {
    if (Status s = ReadStrings(out, key, required); !s.ok() || !Has(key)) return s;
    for (size_t i = 0; i < out.size(); ++i) {
      if (Status s = (*this)[key].At(i).CheckPlaceholders(out[i]); !s.ok()) return s;
    }
    return Status::Ok();
  }
  // Also warns when the text names a side itself: "left" and "right" are wrong on a phone, where
  // the videos are stacked.
  Status CheckPlaceholders(const std::string& text) const {
    for (size_t at = text.find('{'); at != std::string::npos; at = text.find('{', at + 1)) {
      const std::string_view rest = std::string_view(text).substr(at);
      if (rest.substr(0, 3) != "{A}" && rest.substr(0, 3) != "{B}") {
        // The placeholder whole when it closes before the next one opens.
        const size_t close = rest.find_first_of("{}", 1);
        const size_t shown =
            close != std::string_view::npos && rest[close] == '}' && close < 24 ? close + 1 : 12;
        return Error(
            "the only placeholders are {A} and {B} (the two videos, named by their "
            "position on the participant's screen); found '" +
            std::string(rest.substr(0, std::min(rest.size(), shown))) + "'");
      }
    }
    if (const std::string side = SideWord(text); !side.empty() && warnings_ != nullptr)
      warnings_->push_back(path_ + ": says '" + side +
                           "'; on a phone the videos are stacked (top and bottom): name them "
                           "{A} and {B}, which the page writes for the layout shown");
    return Status::Ok();
  }
  Status ReadStrings(std::vector<std::string>& out, const std::string& key, bool required) const {
    if (!Has(key))
      return required ? Error("missing required field '" + key + "' (an array of strings)")
                      : Status::Ok();
    const Node n = (*this)[key];
    if (auto s = n.ExpectArray(); !s.ok()) return s;
    out.clear();
    for (size_t i = 0; i < n.value_.size(); ++i) {
      if (!n.value_[i].is_string()) return n.At(i).Error("expected a string");
      out.push_back(n.value_[i].get<std::string>());
    }
    return Status::Ok();
  }

 private:
  template <typename T>
  Status ReadScalar(T& out, const std::string& key, bool required, const std::string& what,
                    bool (json::*is_type)() const noexcept) const {
    if (!Has(key)) {
      return required ? Error("missing required field '" + key + "' (" + what + ")") : Status::Ok();
    }
    const Node n = (*this)[key];
    if (!(n.value_.*is_type)()) return n.Error("expected " + what);
    out = n.value_.get<T>();
    return Status::Ok();
  }

  // The first whole word "left" or "right" in `text`, any case, as written; "" if none.
  static std::string SideWord(const std::string& text) {
    auto letter = [](char c) { return std::isalpha(static_cast<unsigned char>(c)) != 0; };
    for (size_t i = 0; i < text.size(); ++i) {
      if (!letter(text[i]) || (i > 0 && letter(text[i - 1]))) continue;
      size_t end = i;
      while (end < text.size() && letter(text[end])) ++end;
      std::string word = text.substr(i, end - i);
      std::string lower = word;
      for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (lower == "left" || lower == "right") return word;
      i = end;
    }
    return "";
  }

  const json& value_;
  std::string path_;
  std::vector<std::string>* warnings_;
};

}  // namespace scalestudy::study::protocol_parsing

#define SCALESTUDY_RETURN_IF_ERROR(expr)                             \
  do {                                                               \
    if (::scalestudy::base::Status _s = (expr); !_s.ok()) return _s; \
  } while (false)

#endif  // SERVER_STUDY_PROTOCOL_NODE_H_
