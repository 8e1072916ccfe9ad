// What an automated audit cannot see (issue 29 item 4): the demo completed with the keyboard
// alone (Tab, Shift+Tab, Enter, Space and the arrow keys), the focus always visible and never
// trapped; and no step scrolls sideways at 320 CSS px or at 200 % zoom (a 1280 px window's 640).
#include <gtest/gtest.h>

#include "browser_fixture.h"
#include "store/database.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

constexpr char kTab[] = "\ue004", kEnter[] = "\ue007", kSpace[] = "\ue00d", kLeft[] = "\ue012",
               kRight[] = "\ue014", kDown[] = "\ue015";

class KeyboardTest : public BrowserTest {
 protected:
  // Presses Tab until the focus is on `css` (at most `limit` presses, or the focus is trapped);
  // each focused control must show that it is (an outline or a shadow from :focus-visible).
  void TabTo(const std::string& css, int limit = 40) {
    for (int i = 0; i < limit; ++i) {
      browser_->PressKeys({kTab});
      const json focus = browser_->Execute(
          "const e = document.activeElement; if (!e || e === document.body) return null;"
          "const s = getComputedStyle(e);"
          "return {match: e.matches(arguments[0]), visible: (s.outlineStyle !== 'none' && "
          "parseFloat(s.outlineWidth) > 0) || s.boxShadow !== 'none', what: e.outerHTML.slice(0, "
          "80)};",
          json::array({css}));
      if (focus.is_null()) continue;  // past the page's last control: Tab comes back round
      EXPECT_TRUE(focus["visible"].get<bool>()) << "focus not visible on " << focus["what"];
      if (focus["match"].get<bool>()) return;
    }
    ADD_FAILURE() << "Tab never reached " << css;
  }
  // No sideways scrolling on the current step.
  void ExpectNoSidewaysScroll(const std::string& where) {
    EXPECT_EQ(browser_->Execute("return document.documentElement.scrollWidth <= "
                                "document.documentElement.clientWidth;"),
              true)
        << where << ": "
        << browser_->Execute(
               "return [document.documentElement.scrollWidth, "
               "document.documentElement.clientWidth];");
  }
};

TEST_F(KeyboardTest, TheDemoIsCompletedWithTheKeyboardAlone) {
  for (auto& block : protocol_.blocks) block.feedback.min_exposure_ms = 300;
  StartServer();
  browser_->Navigate(server_->url() + "/s/demo_driver");
  std::string kind = WaitForStepAfter("");
  bool went_back = false;
  for (int guard = 0; guard < 60 && kind != "complete"; ++guard) {
    const std::string step = AppData("step");
    if (kind == "consent" || kind == "instructions") {
      TabTo("button.primary");
      if (!went_back) {  // Shift+Tab goes back the way it came, and Tab forward again
        browser_->PressKeys({kTab}, true);
        EXPECT_EQ(browser_->Execute("return document.activeElement.matches('button.primary');"),
                  false);
        went_back = true;
        TabTo("button.primary");
      }
      browser_->PressKeys({kEnter});
    } else if (kind == "quiz") {
      TabTo("input[type=radio]");  // the group's first option; the arrows choose within it
      for (int i = 0; i < protocol_.quiz[0].correct; ++i) browser_->PressKeys({kDown});
      TabTo("button[type=submit]");
      browser_->PressKeys({kEnter});
    } else if (kind == "query") {
      WaitUntilAnswerable();
      if (ShowsSlider()) {
        TabTo("#slider");
        browser_->PressKeys({kLeft, kLeft});
        TabTo("#submit");
        browser_->PressKeys({kEnter});
      } else {
        TabTo("button.choice");
        browser_->PressKeys({kSpace});
      }
    } else if (kind == "rating") {
      TabTo("input[name=rating]");
      browser_->PressKeys({kRight, kRight, kRight});  // 1 -> 4
      TabTo("button[type=submit]");
      browser_->PressKeys({kEnter});
    } else if (kind == "survey") {
      TabTo("button[type=submit]");
      browser_->PressKeys({kEnter});
    }
    kind = WaitForStepAfter(step);
  }
  ASSERT_EQ(kind, "complete");
  auto db = store::Database::Open(db_).value();
  auto s = db->Prepare("SELECT COUNT(*) FROM answers").value();
  s.Step().value();
  EXPECT_EQ(s.ColumnInt(0), 15);
  auto rating = db->Prepare("SELECT MIN(rating), MAX(rating) FROM ratings").value();
  rating.Step().value();
  EXPECT_EQ(rating.ColumnInt(0), 4);
  EXPECT_EQ(rating.ColumnInt(1), 4);
}

TEST_F(KeyboardTest, NoStepScrollsSidewaysAt320PixelsOrAt200PercentZoom) {
  for (auto& block : protocol_.blocks) block.feedback.min_exposure_ms = 0;
  StartServer();
  for (const auto& [width, height, phone] :
       std::vector<std::tuple<int, int, bool>>{{320, 640, true}, {640, 360, false}}) {
    browser_->EmulateViewport(width, height, phone);
    browser_->Navigate(server_->url() + "/p/" + ParticipantAt("consent"));
    std::string kind = WaitForStepAfter("");
    const std::string size = std::to_string(width) + "x" + std::to_string(height);
    for (int guard = 0; guard < 60 && kind != "complete"; ++guard) {
      const std::string step = AppData("step");
      if (kind == "query") WaitUntilAnswerable();
      ExpectNoSidewaysScroll(size + " " + kind);
      if (kind == "query" || kind == "quiz") Shot("reflow_" + size + "_" + kind);
      AnswerByClicks(kind);  // as in the keyboard walk, but with clicks
      kind = WaitForStepAfter(step);
    }
    ASSERT_EQ(kind, "complete") << size;
    ExpectNoSidewaysScroll(size + " complete");
  }
}

}  // namespace
}  // namespace scalestudy::testing
