#include <random>

#include <gtest/gtest.h>

#include "reasoning/reasoning.h"

namespace hitf::reasoning {
namespace {

const std::vector<std::string> kDesk = {"mug_green_ceramic", "pen_blue_plastic", "book_red_paper",
                                        "perfume_pink_glass", "watch_silver_metal", "cup_white_ceramic"};

struct Case {
  std::string name, text, expected;  // expected desk object, or "" for an error
  ParseErrorKind error = ParseErrorKind::kEmpty;
};

TEST(AnswerParser, AcceptsTheDeviationsRealModelsProduce) {
  const std::vector<Case> cases = {
      {"exact", "1. Analysis: Groups by material.\n2. Recommendation: place next to book_red_paper\n3. Rationale: Paper goes together.",
       "book_red_paper"},
      {"markdown bold", "**1. Analysis:** groups by colour\n**2. Recommendation:** place next to **pen_blue_plastic**\n**3. Rationale:** blue items.",
       "pen_blue_plastic"},
      {"code fence", "```\n1. Analysis: x\n2. Recommendation: place next to mug_green_ceramic\n3. Rationale: y\n```",
       "mug_green_ceramic"},
      {"blank lines and CRLF", "\r\n\r\n1. Analysis: x\r\n\r\n2. Recommendation: place next to cup_white_ceramic\r\n\r\n3. Rationale: y\r\n",
       "cup_white_ceramic"},
      {"no numbers", "Analysis: x\nRecommendation: place next to watch_silver_metal\nRationale: y", "watch_silver_metal"},
      {"other case", "ANALYSIS: x\nrecommendation: Place Next To MUG_GREEN_CERAMIC\nRATIONALE: y", "mug_green_ceramic"},
      {"trailing period", "1. Analysis: x\n2. Recommendation: place next to book_red_paper.\n3. Rationale: y", "book_red_paper"},
      {"angle brackets", "2. Recommendation: place next to <perfume_pink_glass>", "perfume_pink_glass"},
      {"quotes", "2. Recommendation: place next to \"pen_blue_plastic\"", "pen_blue_plastic"},
      {"backticks", "2. Recommendation: place next to `pen_blue_plastic`", "pen_blue_plastic"},
      {"chatter around", "Sure! Here is my answer.\n1. Analysis: x\n2. Recommendation: place next to cup_white_ceramic\n3. Rationale: y\nLet me know if you need more.",
       "cup_white_ceramic"},
      {"label on its own line", "Analysis:\nx\nRecommendation:\nplace next to book_red_paper\nRationale:\ny", "book_red_paper"},
      {"spaces for underscores", "Recommendation: place next to the mug green ceramic", "mug_green_ceramic"},
      {"words in another order", "Recommendation: place next to the green mug", "mug_green_ceramic"},
      {"clause after the name", "Recommendation: place next to book_red_paper, since both are red", "book_red_paper"},
      {"because clause", "Recommendation: place next to watch_silver_metal because metal goes together", "watch_silver_metal"},
      {"misspelt", "Recommendation: place next to perfume_pnik_glass", "perfume_pink_glass"},
      {"bullets", "- Analysis: x\n- Recommendation: place next to pen_blue_plastic\n- Rationale: y", "pen_blue_plastic"},
      {"parenthesised numbers", "(1) Analysis: x\n(2) Recommendation: place next to cup_white_ceramic\n(3) Rationale: y",
       "cup_white_ceramic"},
      {"heading markers", "### Recommendation: place next to book_red_paper", "book_red_paper"},
      {"unlabelled next to", "I would place it next to the cup_white_ceramic.", "cup_white_ceramic"},
      {"hyphen separator", "Recommendation - place next to mug_green_ceramic", "mug_green_ceramic"},
      {"empty", "", "", ParseErrorKind::kEmpty},
      {"whitespace only", " \n\t\n", "", ParseErrorKind::kEmpty},
      {"no recommendation", "1. Analysis: x\n3. Rationale: y", "", ParseErrorKind::kNoRecommendation},
      {"names nothing", "2. Recommendation: place next to", "", ParseErrorKind::kNoObjectNamed},
      {"not on the desk", "2. Recommendation: place next to stapler_black_metal", "", ParseErrorKind::kObjectNotOnDesk},
      {"a receptacle", "2. Recommendation: place next to the window", "", ParseErrorKind::kObjectNotOnDesk},
      {"ambiguous", "2. Recommendation: place next to the ceramic thing", "", ParseErrorKind::kObjectNotOnDesk},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const ParseResult r = ParseAnswer(c.text, kDesk);
    if (c.expected.empty()) {
      EXPECT_FALSE(r.ok()) << "parsed as " << (r.ok() ? r.answer->next_to : "");
      EXPECT_EQ(r.error.kind, c.error) << ParseErrorKindName(r.error.kind) << ": " << r.error.detail;
    } else {
      ASSERT_TRUE(r.ok()) << ParseErrorKindName(r.error.kind) << ": " << r.error.detail;
      EXPECT_EQ(r.answer->next_to, c.expected);
    }
  }
}

TEST(AnswerParser, KeepsAnalysisAndRationaleAndRefusesAmbiguity) {
  const ParseResult r = ParseAnswer("1. Analysis: Groups by colour.\n2. Recommendation: place next to pen_blue_plastic\n"
                                    "3. Rationale: Blue things sit together.",
                                    kDesk);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.answer->analysis, "Groups by colour.");
  EXPECT_EQ(r.answer->rationale, "Blue things sit together.");
  EXPECT_EQ(r.answer->recommended_text, "pen_blue_plastic");
  // two mugs on the desk: "the mug" does not decide
  const ParseResult two = ParseAnswer("Recommendation: place next to the mug", {"mug_green_ceramic", "mug_yellow_ceramic"});
  EXPECT_FALSE(two.ok());
  EXPECT_EQ(two.error.kind, ParseErrorKind::kAmbiguous);
  // one mug: it does
  const ParseResult one = ParseAnswer("Recommendation: place next to the mug", {"mug_green_ceramic", "pen_blue_plastic"});
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(one.answer->next_to, "mug_green_ceramic");
  // an empty desk: nothing can be recommended
  EXPECT_FALSE(ParseAnswer("Recommendation: place next to mug_green_ceramic", {}).ok());
}

// random bytes and mutated answers never crash and never name an object that is not on the desk
TEST(AnswerParser, FuzzNeverCrashesAndNeverLeavesTheDesk) {
  std::mt19937 rng(2024);
  const std::string base = "1. Analysis: Groups by material.\n2. Recommendation: place next to **book_red_paper**.\n"
                           "3. Rationale: Paper goes together.";
  int parsed = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    std::string text;
    if (iter % 2 == 0) {
      text.resize(rng() % 300);
      for (char& c : text) c = char(rng() % 256);
    } else {
      text = base;
      const int edits = 1 + int(rng() % 8);
      for (int e = 0; e < edits && !text.empty(); ++e) {
        const size_t at = rng() % text.size();
        switch (rng() % 4) {
          case 0: text.erase(at, 1 + rng() % 5); break;
          case 1: text.insert(at, 1, char(rng() % 256)); break;
          case 2: text[at] = char(rng() % 256); break;
          default: text.insert(at, text.substr(rng() % text.size(), rng() % 20)); break;
        }
      }
    }
    const ParseResult r = ParseAnswer(text, kDesk);
    if (r.ok()) {
      ++parsed;
      EXPECT_NE(std::find(kDesk.begin(), kDesk.end(), r.answer->next_to), kDesk.end()) << "not on the desk: " << r.answer->next_to;
    } else {
      EXPECT_FALSE(r.error.detail.empty());
    }
  }
  EXPECT_GT(parsed, 1000) << "mutated answers should often still parse";
}

}  // namespace
}  // namespace hitf::reasoning
