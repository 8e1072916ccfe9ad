// The participant pages in the study's language (web/i18n/, the protocol's "language"): the demo
// walked in German and in Arabic (right to left) finds no word of the English catalog on any step,
// and in Arabic an answer for the right-hand video is stored for the video shown on the right.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "browser_fixture.h"
#include "store/database.h"
#include "study/message_catalog.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

json ReadJson(const std::string& path) { return json::parse(std::ifstream(path)); }

// Every text the protocol supplies replaced by a marker, so that whatever English is left on the
// page comes from the page itself.
void MarkProtocolTexts(json& node, int& counter) {
  static const std::set<std::string> kTextKeys = {"title",    "text",      "instructions",
                                                  "question", "options",   "explanation",
                                                  "label",    "statement", "labels"};
  if (node.is_object()) {
    for (auto& [key, value] : node.items()) {
      if (kTextKeys.count(key) && value.is_string()) {
        value = "«" + std::to_string(++counter) + "»";
      } else if (kTextKeys.count(key) && value.is_array()) {
        for (auto& item : value)
          if (item.is_string()) item = "«" + std::to_string(++counter) + "»";
      } else {
        MarkProtocolTexts(value, counter);
      }
    }
  } else if (node.is_array()) {
    for (auto& item : node) MarkProtocolTexts(item, counter);
  }
}

class LanguagesTest : public BrowserTest {
 protected:
  // The demo protocol in `language`, its own texts marked, answered at once.
  void ServeDemoIn(const std::string& language) {
    json text = ReadJson(std::string(SCALESTUDY_SOURCE_DIR) + "/study_protocols/demo_driver.json");
    int counter = 0;
    MarkProtocolTexts(text, counter);
    text["language"] = language;
    protocol_ = study::ParseProtocol(text.dump(), "demo_driver.json",
                                     std::string(SCALESTUDY_SOURCE_DIR) + "/study_protocols")
                    .value();
    for (auto& block : protocol_.blocks) block.feedback.min_exposure_ms = 300;
    StartServer();
  }

  // The English catalog's words: each text, and each piece of a template between placeholders,
  // that the `language` catalog does not share (a bare "A" is the same in every language).
  std::vector<std::string> EnglishWords(const std::string& language) {
    const std::string dir = std::string(SCALESTUDY_SOURCE_DIR) + "/web/i18n/";
    const json en = ReadJson(dir + "en.json"), other = ReadJson(dir + language + ".json");
    std::vector<std::string> words;
    for (const auto& [key, value] : en.items()) {
      if (key.starts_with("_")) continue;
      std::vector<std::string> texts;
      if (value.is_string()) texts.push_back(value);
      if (value.is_array())
        for (const auto& item : value) texts.push_back(item);
      for (const std::string& t : texts) {
        // The literal pieces of "Step {n} of {total}": "Step", "of".
        std::string piece;
        for (size_t i = 0; i <= t.size(); ++i) {
          if (i == t.size() || t[i] == '{') {
            while (!piece.empty() &&
                   std::string(" ·().:,!?↻⟲").find(piece.back()) != std::string::npos)
              piece.pop_back();
            while (!piece.empty() &&
                   std::string(" ·().:,!?↻⟲").find(piece.front()) != std::string::npos)
              piece.erase(0, 1);
            const bool shared = other.dump().find(piece) != std::string::npos;
            if (piece.size() >= 4 && !shared) words.push_back(piece);
            piece.clear();
            if (i < t.size()) i = t.find('}', i);
            if (i == std::string::npos) break;
          } else {
            piece += t[i];
          }
        }
      }
    }
    return words;
  }

  // What the page says: its text, its title, and the accessible names and values of its controls.
  std::string PageWords() {
    return browser_->Execute(
        "const parts = [document.title, document.body.innerText];"
        "for (const e of document.querySelectorAll('[aria-label],[title],[aria-valuetext]'))"
        "  parts.push(e.getAttribute('aria-label') || '', e.getAttribute('title') || '',"
        "             e.getAttribute('aria-valuetext') || '');"
        "return parts.join('\\n');");
  }

  // English words of the catalog found on the current page (none expected).
  std::string EnglishOnPage(const std::vector<std::string>& english) {
    const std::string page = PageWords();
    std::string found;
    for (const std::string& word : english)
      if (page.find(word) != std::string::npos) found += "'" + word + "' ";
    return found;
  }

  // Walks the demo in `language` to its end, checking every step; `on_query` may answer a query
  // itself (true) instead of the walk's default answer.
  void WalkDemo(const std::string& language,
                const std::function<bool(const std::string& kind, int index)>& on_query) {
    const std::vector<std::string> english = EnglishWords(language);
    ASSERT_GT(english.size(), 50u);
    browser_->Navigate(server_->url() + "/s/demo_driver");
    std::string kind = WaitForStepAfter("");
    EXPECT_EQ(browser_->Execute("return document.documentElement.lang;"), language);
    EXPECT_EQ(browser_->Execute("return document.documentElement.dir;"),
              study::TextDirection(language));
    bool quiz_failed = false;
    int queries = 0;
    std::set<std::string> shot;
    for (int guard = 0; guard < 60 && kind != "complete"; ++guard) {
      const std::string step = AppData("step");
      if (kind == "query") WaitUntilAnswerable();
      EXPECT_EQ(EnglishOnPage(english), "") << language << ", step " << kind;
      const std::string shape =
          kind == "query" ? (ShowsSlider() ? "query_scale" : "query_soft") : kind;
      if (!shot.count(shape)) {
        Shot(language + "_" + shape);
        shot.insert(shape);
      }
      if (kind == "consent" || kind == "instructions") {
        browser_->Click("button.primary");
      } else if (kind == "quiz") {
        const int answer = quiz_failed ? protocol_.quiz[0].correct : 0;
        browser_->Click("input[value='" + std::to_string(answer) + "']");
        browser_->Click("button[type=submit]");
        if (!quiz_failed) {  // the feedback on a wrong answer, in the language too
          ASSERT_TRUE(browser_->WaitFor("return !!document.querySelector('fieldset.wrong');"));
          EXPECT_EQ(EnglishOnPage(english), "") << language << ", quiz feedback";
          quiz_failed = true;
          continue;
        }
      } else if (kind == "query") {
        if (!on_query(kind, queries++)) {
          if (ShowsSlider()) {
            browser_->Type("#slider", "\ue012");
            EXPECT_EQ(EnglishOnPage(english), "") << language << ", slider moved";
            browser_->Click("#submit");
          } else {
            browser_->Click("button.choice[data-value='0']");
          }
        }
      } else if (kind == "rating") {
        browser_->Click("input[name=rating][value='4']");
        browser_->Click("button[type=submit]");
      } else if (kind == "survey") {
        browser_->Click("button[type=submit]");
      }
      kind = WaitForStepAfter(step);
    }
    ASSERT_EQ(kind, "complete");
    EXPECT_EQ(EnglishOnPage(english), "") << language << ", completion";
    Shot(language + "_complete");
  }
};

TEST_F(LanguagesTest, EveryCatalogHasEveryKeyAndThePagesKnowEachLanguage) {
  const std::string dir = std::string(SCALESTUDY_SOURCE_DIR) + "/web/i18n/";
  const json en = ReadJson(dir + "en.json");
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    files.push_back(entry.path().stem().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, study::CatalogLanguages());
  // i18n.js names them for a page shown before its study is known.
  std::ifstream script(std::string(SCALESTUDY_SOURCE_DIR) + "/web/assets/i18n.js");
  const std::string js((std::istreambuf_iterator<char>(script)), {});
  std::string listed = "[";
  for (const auto& language : files) listed += (listed.size() > 1 ? ", '" : "'") + language + "'";
  EXPECT_NE(js.find("const LANGUAGES = " + listed + "];"), std::string::npos) << listed;
  for (const auto& language : files) {
    const json catalog = ReadJson(dir + language + ".json");
    for (const auto& [key, value] : en.items()) {
      ASSERT_TRUE(catalog.contains(key)) << language << " lacks " << key;
      EXPECT_EQ(catalog[key].type(), value.type()) << language << ": " << key;
      if (value.is_string()) {  // the same placeholders
        auto placeholders = [](const std::string& t) {
          std::multiset<std::string> out;
          for (size_t at = t.find('{'); at != std::string::npos; at = t.find('{', at + 1))
            out.insert(t.substr(at, t.find('}', at) - at + 1));
          return out;
        };
        EXPECT_EQ(placeholders(catalog[key]), placeholders(value)) << language << ": " << key;
      }
    }
    EXPECT_EQ(catalog.size(), en.size()) << language << " has keys English lacks";
  }
}

TEST_F(LanguagesTest, TheDemoInGermanShowsNoEnglishWordOfThePages) {
  ServeDemoIn("de");
  WalkDemo("de", [](const std::string&, int) { return false; });
  // The protocol's defaults are German too: the slider's ends and the soft choice's middle.
  EXPECT_EQ(protocol_.blocks[0].feedback.label_a, "Deutlich lieber A");
  EXPECT_EQ(protocol_.blocks[1].feedback.label_neutral, "Etwa gleich");
}

// Right to left: A is the first video in reading order, so it is on the right; the {A} text, the
// slider's A end and the A button are on the right too, and an answer for the right-hand video
// is stored as a preference for A.
TEST_F(LanguagesTest, InArabicTheRightHandVideoIsTheOneAnAnswerPrefers) {
  ServeDemoIn("ar");
  bool slider_checked = false, choice_checked = false;
  WalkDemo("ar", [&](const std::string&, int index) {
    if (index == 0) {  // on a phone the videos stack, A on top, and {A} says so
      browser_->SetWindowSize(390, 844);
      EXPECT_EQ(browser_->Execute("const f = [...document.querySelectorAll('.videos figure')];"
                                  "return f[0].getBoundingClientRect().top < "
                                  "f[1].getBoundingClientRect().top && f[0].dataset.side === 'A';"),
                true);
      Shot("ar_query_phone");
      browser_->SetWindowSize(1280, 900);
    }
    const json right = browser_->Execute(
        "const f = [...document.querySelectorAll('.videos figure')];"
        "const r = f.map(x => x.getBoundingClientRect());"
        "return f[r[0].left > r[1].left ? 0 : 1].dataset.side;");
    EXPECT_EQ(right, "A");
    if (ShowsSlider()) {
      if (slider_checked) return false;
      // The participant drags towards the right-hand video: a click near the slider's right end.
      const int half = browser_
                           ->Execute(
                               "return Math.floor(document.getElementById('slider')"
                               ".getBoundingClientRect().width / 2);")
                           .get<int>();
      browser_->ClickAt("#slider", half - 4, 0);
      EXPECT_EQ(
          browser_->Execute(
              "const s = [...document.querySelectorAll('.slider-labels span')];"
              "return s[0].getBoundingClientRect().left > s[2].getBoundingClientRect().left;"),
          true)
          << "the A end's label is on the right";
      Shot("ar_query_scale_right");
      browser_->Click("#submit");
      slider_checked = true;
      return true;
    }
    if (choice_checked) return false;
    // The button under the right-hand video: the rightmost of the three.
    browser_->Execute(
        "const b = [...document.querySelectorAll('button.choice')];"
        "b.sort((x, y) => y.getBoundingClientRect().left - x.getBoundingClientRect().left);"
        "b[0].click();");
    choice_checked = true;
    return true;
  });
  EXPECT_TRUE(slider_checked && choice_checked);
  auto db = store::Database::Open(db_).value();
  auto first_value = [&](const std::string& feedback) {
    auto s = db->Prepare(
                   "SELECT a.value FROM answers a JOIN queries q ON q.step_id = a.step_id JOIN "
                   "steps s ON s.id = a.step_id WHERE q.feedback = '" +
                   feedback + "' ORDER BY s.step_index LIMIT 1")
                 .value();
    EXPECT_TRUE(s.Step().value());
    return s.ColumnDouble(0);
  };
  EXPECT_GT(first_value("scale"), 0.8) << "a slider answer at the right end prefers A";
  EXPECT_EQ(first_value("soft_choice"), 1.0) << "the right-hand button prefers A";
}

}  // namespace
}  // namespace scalestudy::testing
