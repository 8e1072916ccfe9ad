// axe-core (npm, pinned in tests/web/package-lock.json, installed by scripts/setup for the tests
// only) inside the browser on every kind of participant page, at 1280x720, 1366x768 and 390x844:
// WCAG 2.2 AA's automated rules (target size included) find nothing, so that 0 violations stays 0.
#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "browser_fixture.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

constexpr char kAxePath[] = SCALESTUDY_SOURCE_DIR "/tests/web/node_modules/axe-core/axe.min.js";

class AxeTest : public BrowserTest {
 protected:
  // The violations axe finds on the page as it is now: "rule: target, ..." per line.
  std::string Violations() {
    if (browser_->Execute("return typeof axe;") != "object") {
      std::ifstream in(kAxePath);
      const std::string axe((std::istreambuf_iterator<char>(in)), {});
      browser_->Execute(axe + "\nreturn true;");
    }
    const json result = browser_->ExecuteAsync(
        "const done = arguments[arguments.length - 1];"
        "axe.run(document, {runOnly: {type: 'tag', values: ['wcag2a', 'wcag2aa', 'wcag21a', "
        "'wcag21aa', 'wcag22aa']}, resultTypes: ['violations']})"
        "  .then(r => done(r.violations.map(v => v.id + ': ' + v.nodes.map(n => "
        "n.target.join(' ')).join(', '))), e => done(['axe failed: ' + e]));");
    std::string lines;
    for (const auto& v : result) lines += v.get<std::string>() + "\n";
    return lines;
  }
};

TEST_F(AxeTest, EveryPageKindAtThreeSizesHasNoViolation) {
  ASSERT_TRUE(std::ifstream(kAxePath).good())
      << kAxePath << " is missing: run scripts/setup (npm ci --prefix tests/web)";
  for (auto& block : protocol_.blocks) block.feedback.min_exposure_ms = 0;
  StartServer();
  for (const auto& [width, height, phone] : std::vector<std::tuple<int, int, bool>>{
           {1280, 720, false}, {1366, 768, false}, {390, 844, true}}) {
    const std::string size = std::to_string(width) + "x" + std::to_string(height);
    browser_->EmulateViewport(width, height, phone);
    browser_->Navigate(server_->url() + "/p/" + std::string(32, 'A'));  // an unknown link
    ASSERT_TRUE(browser_->WaitFor("return !!document.querySelector('.error');"));
    EXPECT_EQ(Violations(), "") << size << " unknown link";
    browser_->Navigate(server_->url() + "/p/" + ParticipantAt("consent"));
    std::string kind = WaitForStepAfter("");
    std::set<std::string> audited;
    bool quiz_failed = false;
    for (int guard = 0; guard < 60 && kind != "complete"; ++guard) {
      const std::string step = AppData("step");
      const bool slider = kind == "query" && ShowsSlider();
      const std::string shape = kind == "query" ? (slider ? "query_scale" : "query_soft") : kind;
      if (kind == "query") WaitUntilAnswerable();
      if (audited.insert(shape).second) {
        EXPECT_EQ(Violations(), "") << size << " " << shape;
      }
      if (kind == "quiz" && !quiz_failed) {  // first a wrong answer, marked with its explanation
        browser_->Click("input[value='0']");
        browser_->Click("button[type=submit]");
        ASSERT_TRUE(browser_->WaitFor("return !!document.querySelector('fieldset.wrong');"));
        EXPECT_EQ(Violations(), "") << size << " quiz feedback";
        quiz_failed = true;
        continue;
      }
      if (slider && audited.insert("query_scale_answered").second) {  // the moved slider too
        browser_->Type("#slider", "\ue012");
        EXPECT_EQ(Violations(), "") << size << " slider moved";
        browser_->Click("#submit");
      } else {
        AnswerByClicks(kind);
      }
      kind = WaitForStepAfter(step);
    }
    ASSERT_EQ(kind, "complete") << size;
    EXPECT_EQ(Violations(), "") << size << " complete";
  }
}

// The practice question and the feedback after it, at desktop and phone sizes.
TEST_F(AxeTest, ThePracticeQuestionAndItsFeedbackHaveNoViolation) {
  ASSERT_TRUE(std::ifstream(kAxePath).good());
  protocol_ = DemoWithPracticeQuestions();
  for (auto& block : protocol_.blocks) block.feedback.min_exposure_ms = 0;
  StartServer();
  for (const auto& [width, height, phone] :
       std::vector<std::tuple<int, int, bool>>{{1280, 720, false}, {390, 844, true}}) {
    const std::string size = std::to_string(width) + "x" + std::to_string(height);
    browser_->EmulateViewport(width, height, phone);
    browser_->Navigate(server_->url() + "/p/" + ParticipantAt("query"));
    ASSERT_TRUE(browser_->WaitFor("return !!document.querySelector('.practice-banner');"));
    WaitUntilAnswerable();
    EXPECT_EQ(Violations(), "") << size << " practice question";
    AnswerByClicks("query");
    ASSERT_TRUE(browser_->WaitFor(
        "return document.getElementById('app').dataset.kind === 'practice_feedback';"));
    EXPECT_EQ(Violations(), "") << size << " practice feedback";
  }
}

}  // namespace
}  // namespace scalestudy::testing
