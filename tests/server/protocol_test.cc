#include "study/protocol.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "shipped_protocol_path.h"
#include "study/step_plan.h"

namespace scalestudy::study {
namespace {

using scalestudy::testing::ShippedProtocolPath;

TEST(ProtocolTest, DemoLoadsAsTheIssueDescribes) {
  const Protocol p = LoadProtocol(ShippedProtocolPath("demo_driver.json")).value();
  EXPECT_EQ(p.study_id, "demo_driver");
  EXPECT_EQ(p.quiz.size(), 1u);
  ASSERT_EQ(p.blocks.size(), 3u);
  EXPECT_EQ(p.blocks[0].feedback.kind, FeedbackKind::kScale);
  EXPECT_DOUBLE_EQ(p.blocks[0].feedback.epsilon, 0.1);
  EXPECT_EQ(p.blocks[0].algorithm, study::Algorithm::kInformationGain);
  EXPECT_EQ(p.blocks[1].feedback.kind, FeedbackKind::kSoftChoice);
  EXPECT_EQ(p.blocks[1].feedback.label_neutral, "About equal");
  EXPECT_EQ(p.blocks[2].role, BlockRole::kValidation);
  for (const auto& b : p.blocks) EXPECT_EQ(b.queries, 5);
  // Relative paths resolve against the protocol's folder.
  EXPECT_NE(p.trajectories.features.find("data/demo_driver/features.csv"), std::string::npos);
  EXPECT_EQ(p.trajectories.features.find("study_protocols/../"), std::string::npos);
  EXPECT_EQ(p.trajectories.generate_environment, "driver");
  // The answer floors' defaults: the page waits a second, the server refuses under 300 ms.
  EXPECT_EQ(p.min_answer_ms, 300);
  for (const auto& b : p.blocks) EXPECT_EQ(b.feedback.min_exposure_ms, 1000);
  EXPECT_FALSE(p.seed.has_value());  // random participant seeds unless asked
}

TEST(ProtocolTest, FetchExperimentsMatchThePaper) {
  for (const auto& [file, learning] :
       {std::pair{"fetch_experiment1.json", 3}, std::pair{"fetch_experiment2.json", 2}}) {
    const Protocol p = LoadProtocol(ShippedProtocolPath(file)).value();
    EXPECT_DOUBLE_EQ(p.model.sigma, 0.35) << file;
    EXPECT_EQ(p.quiz.size(), 2u);
    EXPECT_EQ(p.preference_form.size(), 5u);
    EXPECT_TRUE(p.randomize_block_order);
    int learning_blocks = 0, validation = 0;
    for (const auto& b : p.blocks) {
      EXPECT_EQ(b.queries, 10);
      if (b.feedback.kind == FeedbackKind::kScale) {
        EXPECT_DOUBLE_EQ(b.feedback.epsilon, 0.1);
      }
      learning_blocks += b.role == BlockRole::kLearning;
      if (b.role == BlockRole::kValidation) {
        ++validation;
        EXPECT_EQ(b.feedback.kind, FeedbackKind::kScale);
      }
    }
    EXPECT_EQ(learning_blocks, learning) << file;
    EXPECT_EQ(validation, 1);
    EXPECT_EQ(p.post_survey.size(), 5u);  // easiness and expressiveness of both, and comments
    EXPECT_EQ(p.trajectories.generate_size, 120);
  }
}

nlohmann::json Demo() {
  std::ifstream in(ShippedProtocolPath("demo_driver.json"));
  return nlohmann::json::parse(in);
}

struct BadProtocol {
  const char* name;
  std::function<void(nlohmann::json&)> mutate;
  const char* expected;  // substring of the error: the JSON path and what is wrong
};

void PrintTo(const BadProtocol& b, std::ostream* out) { *out << b.name; }

class BadProtocolTest : public ::testing::TestWithParam<BadProtocol> {};

TEST_P(BadProtocolTest, ErrorNamesThePath) {
  nlohmann::json j = Demo();
  GetParam().mutate(j);
  auto p = ParseProtocol(j.dump(), "bad.json");
  ASSERT_FALSE(p.ok()) << GetParam().name;
  EXPECT_NE(p.status().message().find(GetParam().expected), std::string::npos)
      << p.status().message();
  EXPECT_EQ(p.status().message().rfind("bad.json: ", 0), 0u) << p.status().message();
}

INSTANTIATE_TEST_SUITE_P(
    Mistakes, BadProtocolTest,
    ::testing::Values(
        BadProtocol{"MissingStudyId", [](auto& j) { j["study"].erase("id"); },
                    "$.study: missing required field 'id'"},
        BadProtocol{"StudyIdWithSpaces", [](auto& j) { j["study"]["id"] = "my study"; },
                    "$.study.id: use only letters"},
        BadProtocol{"UnknownLanguage", [](auto& j) { j["language"] = "fr"; },
                    "$.language: unknown language 'fr' (the pages speak ar, de, en, es, zh-Hans"},
        BadProtocol{"LanguageNotAString", [](auto& j) { j["language"] = 7; }, "$.language"},
        BadProtocol{"DescriptionNotAText",
                    [](auto& j) { j["trajectories"]["descriptions"] = {{"d001", 3}}; },
                    "$.trajectories.descriptions.d001"},
        BadProtocol{"DescriptionEmpty",
                    [](auto& j) { j["trajectories"]["descriptions"] = {{"d001", ""}}; },
                    "$.trajectories.descriptions.d001: must not be empty"},
        BadProtocol{"TypoInField", [](auto& j) { j["blokcs"] = j["blocks"]; },
                    "$: unknown field 'blokcs'"},
        BadProtocol{"EpsilonNotDividingTwo",
                    [](auto& j) { j["blocks"][0]["feedback"]["epsilon"] = 0.3; },
                    "$.blocks[0].feedback.epsilon: epsilon must divide 2"},
        BadProtocol{"UnknownAlgorithm", [](auto& j) { j["blocks"][0]["algorithm"] = "entropy"; },
                    "$.blocks[0].algorithm: unknown query strategy 'entropy'"},
        BadProtocol{"MissingAlgorithm", [](auto& j) { j["blocks"][1].erase("algorithm"); },
                    "$.blocks[1]: missing required field 'algorithm'"},
        BadProtocol{"ValidationWithAlgorithm",
                    [](auto& j) { j["blocks"][2]["algorithm"] = "information"; },
                    "$.blocks[2].algorithm: validation blocks are random pairs"},
        BadProtocol{"UnknownFeedback",
                    [](auto& j) { j["blocks"][0]["feedback"]["type"] = "likert"; },
                    "$.blocks[0].feedback.type: unknown feedback type 'likert'"},
        BadProtocol{"SliderStartOffGrid",
                    [](auto& j) { j["blocks"][0]["feedback"]["slider_start"] = 0.05; },
                    "$.blocks[0].feedback: slider_start must be a level"},
        BadProtocol{"QueriesNotInteger", [](auto& j) { j["blocks"][0]["queries"] = "five"; },
                    "$.blocks[0].queries: expected an integer"},
        BadProtocol{"DuplicateBlock", [](auto& j) { j["blocks"][1]["id"] = "scale_information"; },
                    "$.blocks[1].id: duplicate block id"},
        BadProtocol{"NoBlocks", [](auto& j) { j["blocks"] = nlohmann::json::array(); },
                    "$.blocks: needs at least one block"},
        BadProtocol{"QuizAnswerOutOfRange", [](auto& j) { j["quiz"][0]["correct"] = 3; },
                    "$.quiz[0].correct: must be the index"},
        BadProtocol{"MissingConsent", [](auto& j) { j.erase("consent"); },
                    "$: missing required field 'consent'"},
        BadProtocol{"BadSigma", [](auto& j) { j["model"]["sigma"] = 0; },
                    "$.model: sigma must be in"},
        BadProtocol{"BadThinning", [](auto& j) { j["model"]["thinning"] = 0; },
                    "$.model: thinning must be at least 1"},
        BadProtocol{"NegativeMoveSweeps", [](auto& j) { j["model"]["move_sweeps"] = -1; },
                    "$.model: move_sweeps must be non-negative"},
        BadProtocol{"MoveSweepsNotAnInteger", [](auto& j) { j["model"]["move_sweeps"] = "many"; },
                    "$.model.move_sweeps"},
        BadProtocol{"RedirectNotHttps",
                    [](auto& j) { j["completion"]["redirect_url"] = "http://x"; },
                    "$.completion.redirect_url: must start with https://"},
        BadProtocol{"BadFormFieldType", [](auto& j) { j["post_survey"][0]["type"] = "slider"; },
                    "$.post_survey[0].type: unknown field type 'slider'"},
        BadProtocol{"CapZero", [](auto& j) { j["participants"]["cap"] = 0; },
                    "$.participants.cap: must be at least 1"},
        BadProtocol{"GenerateUnknown",
                    [](auto& j) { j["trajectories"]["generate"]["environment"] = "kitchen"; },
                    "$.trajectories.generate.environment: expected driver or fetch"},
        BadProtocol{"NegativeExposure",
                    [](auto& j) { j["blocks"][1]["feedback"]["min_exposure_ms"] = -1; },
                    "$.blocks[1].feedback.min_exposure_ms: must be in [0, 60000]"},
        BadProtocol{"AnswerFloorAboveExposure",
                    [](auto& j) {
                      j["min_answer_ms"] = 800;
                      j["blocks"][2]["feedback"]["min_exposure_ms"] = 500;
                    },
                    "$.blocks[2].feedback: min_exposure_ms (500) is below min_answer_ms (800)"},
        BadProtocol{"AnswerFloorNotInteger", [](auto& j) { j["min_answer_ms"] = "300"; },
                    "$.min_answer_ms: expected an integer"},
        BadProtocol{"AnswerFloorTooHigh", [](auto& j) { j["min_answer_ms"] = 60001; },
                    "$.min_answer_ms: must be in [0, 60000]"},
        BadProtocol{"SeedNegative", [](auto& j) { j["seed"] = -1; },
                    "$.seed: expected an integer in [0, 9007199254740991]"},
        BadProtocol{"SeedNotExactInJson", [](auto& j) { j["seed"] = 9007199254740992ULL; },
                    "$.seed: expected an integer in [0, 9007199254740991]"},
        BadProtocol{"SeedFraction", [](auto& j) { j["seed"] = 1.5; },
                    "$.seed: expected an integer in [0, 9007199254740991]"},
        BadProtocol{"SeedString", [](auto& j) { j["seed"] = "7"; },
                    "$.seed: expected an integer in [0, 9007199254740991]"},
        BadProtocol{"AttentionCheckAfterTheBlock",
                    [](auto& j) { j["blocks"][2]["attention_checks"][0]["after_query"] = 6; },
                    "$.blocks[2].attention_checks[0].after_query: must be in [1, 5]"},
        BadProtocol{"AttentionCheckUnknownExpectation",
                    [](auto& j) { j["blocks"][2]["attention_checks"][0]["expect"] = "left"; },
                    "$.blocks[2].attention_checks[0].expect: unknown expectation 'left' (known: "
                    "a, equal, b)"},
        BadProtocol{"AttentionCheckDominatedPairOfOne",
                    [](auto& j) { j["blocks"][2]["attention_checks"][0]["expect"] = "a"; },
                    "$.blocks[2].attention_checks[0].expect: a check expecting \"a\" needs two "
                    "different trajectories"},
        BadProtocol{"AttentionCheckUnknownKey",
                    [](auto& j) { j["blocks"][2]["attention_checks"][0]["after"] = 2; },
                    "$.blocks[2].attention_checks[0]: unknown field 'after'"},
        BadProtocol{"AttentionCheckWithoutPair",
                    [](auto& j) { j["blocks"][2]["attention_checks"][0].erase("b"); },
                    "$.blocks[2].attention_checks[0]: missing required field 'b'"},
        BadProtocol{"PlaceholderMisspelt",
                    [](auto& j) { j["instructions"] = "Video {a} and video {B}."; },
                    "$.instructions: the only placeholders are {A} and {B}"},
        BadProtocol{"PlaceholderInAQuizOption",
                    [](auto& j) { j["quiz"][0]["options"][1] = "{left}"; },
                    "$.quiz[0].options[1]: the only placeholders are {A} and {B}"},
        BadProtocol{"PlaceholderInAFieldLabel",
                    [](auto& j) { j["post_survey"][0]["label"] = "About {video}?"; },
                    "$.post_survey[0].label: the only placeholders are {A} and {B}"},
        BadProtocol{"AttentionCheckToleranceAboveOne",
                    [](auto& j) { j["blocks"][2]["attention_checks"][0]["tolerance"] = 1.5; },
                    "$.blocks[2].attention_checks[0].tolerance: must be in [0, 1]"},
        BadProtocol{"AttentionCheckToleranceNotANumber",
                    [](auto& j) { j["blocks"][2]["attention_checks"][0]["tolerance"] = "0.3"; },
                    "$.blocks[2].attention_checks[0].tolerance: expected a number"},
        BadProtocol{"AttentionCheckToleranceOfADominatedPair",
                    [](auto& j) {
                      j["blocks"][2]["attention_checks"][0] = {
                          {"after_query", 1}, {"a", "d1"}, {"b", "d2"}, {"expect", "a"},
                          {"tolerance", 0.3}};
                    },
                    "$.blocks[2].attention_checks[0].tolerance: only a check expecting \"equal\" "
                    "has a tolerance"},
        BadProtocol{"NormalizeUnknown",
                    [](auto& j) { j["trajectories"]["normalize"] = "minmax"; },
                    "$.trajectories.normalize: unknown feature normalization 'minmax' (expected "
                    "zscore, range or none)"},
        BadProtocol{"NormalizeNotAString", [](auto& j) { j["trajectories"]["normalize"] = true; },
                    "$.trajectories.normalize: expected a string"},
        BadProtocol{"RequireWatchedNotABoolean",
                    [](auto& j) { j["blocks"][0]["require_watched"] = "yes"; },
                    "$.blocks[0].require_watched: expected true or false"}),
    [](const auto& info) { return std::string(info.param.name); });

// The shipped protocols name the videos by the layout ({A}, {B}), explain their quiz answers and
// say what the rating shows; the Fetch studies' learning blocks wait for both videos to end, as
// the paper's participants watched both.
TEST(ProtocolTest, ShippedTextsFollowTheLayoutAndFetchLearningWaitsForTheVideos) {
  for (const char* file :
       {"demo_driver.json", "fetch_experiment1.json", "fetch_experiment2.json"}) {
    const Protocol p = LoadProtocol(ShippedProtocolPath(file)).value();
    EXPECT_NE(p.instructions.find("{A}"), std::string::npos) << file;
    EXPECT_NE(p.instructions.find("{B}"), std::string::npos) << file;
    for (const auto& q : p.quiz) EXPECT_FALSE(q.explanation.empty()) << file << " " << q.id;
    EXPECT_NE(p.rating.explanation.find("your answers"), std::string::npos) << file;
    const bool fetch = std::string(file).rfind("fetch", 0) == 0;
    for (const auto& b : p.blocks) {
      EXPECT_EQ(b.require_watched.value_or(p.require_videos_watched),
                fetch && b.role == BlockRole::kLearning)
          << file << " " << b.id;
    }
  }
}

// An "equal" check's tolerance (default 0.2) and the features' normalization (default none).
TEST(ProtocolTest, ToleranceAndNormalizationAreReadWithTheirDefaults) {
  nlohmann::json j = Demo();
  j["trajectories"].erase("normalize");
  Protocol p = ParseProtocol(j.dump(), "p.json").value();
  EXPECT_EQ(p.trajectories.normalize, learner::FeatureScaling::kNone);
  EXPECT_DOUBLE_EQ(p.blocks[2].attention_checks[0].tolerance, 0.2);
  j["trajectories"]["normalize"] = "range";
  j["blocks"][2]["attention_checks"][0]["tolerance"] = 0.5;
  p = ParseProtocol(j.dump(), "p.json").value();
  EXPECT_EQ(p.trajectories.normalize, learner::FeatureScaling::kRange);
  EXPECT_DOUBLE_EQ(p.blocks[2].attention_checks[0].tolerance, 0.5);
  EXPECT_EQ(LoadProtocol(ShippedProtocolPath("demo_driver.json")).value().trajectories.normalize,
            learner::FeatureScaling::kZScore);
}

// "language": the pages' words and the texts the protocol leaves out in that language; what the
// protocol gives stays as given.
TEST(ProtocolTest, TheLanguageGivesTheDefaultTextsAndKeepsTheGivenOnes) {
  nlohmann::json j = Demo();
  EXPECT_EQ(ParseProtocol(j.dump(), "p.json").value().language, "en");
  j["language"] = "es";
  j.erase("rating");
  j["blocks"][0]["feedback"]["label_neutral"] = "Me da igual";
  Protocol p = ParseProtocol(j.dump(), "p.json").value();
  EXPECT_EQ(p.language, "es");
  EXPECT_EQ(p.blocks[0].feedback.label_a, "Prefiero claramente A");
  EXPECT_EQ(p.blocks[0].feedback.label_neutral, "Me da igual");
  EXPECT_EQ(p.blocks[1].feedback.label_neutral, "Más o menos igual");  // soft choice
  EXPECT_EQ(p.rating.labels.front(), "Totalmente en desacuerdo");
  EXPECT_EQ(p.rating.statement,
            "La trayectoria mostrada se ajusta a mis preferencias para la tarea.");
}

// A participant text that says "left" or "right" is valid but wrong on a phone: a warning names
// its path; words that merely contain them ("leftover", "bright") and other fields do not count.
TEST(ProtocolTest, TextsThatNameASideAreWarnedAbout) {
  nlohmann::json j = Demo();
  j["instructions"] = "The video on the Left is {A}.";
  j["quiz"][0]["options"][1] = "Towards the right";
  j["post_survey"][0]["label"] = "A bright, leftover, upright question?";
  j["study"]["title"] = "Left or right";  // the title is not a participant text checked here
  const Protocol p = ParseProtocol(j.dump(), "p.json").value();
  ASSERT_EQ(p.warnings.size(), 2u) << ::testing::PrintToString(p.warnings);
  EXPECT_EQ(p.warnings[0].find("p.json: $.instructions: says 'Left'"), 0u) << p.warnings[0];
  EXPECT_NE(p.warnings[0].find("{A} and {B}"), std::string::npos);
  EXPECT_EQ(p.warnings[1].find("p.json: $.quiz[0].options[1]: says 'right'"), 0u) << p.warnings[1];
  for (const char* file : {"demo_driver.json", "fetch_experiment1.json", "fetch_experiment2.json",
                           "fetch_pilot.json", "fetch_between_subjects.json"})
    EXPECT_TRUE(LoadProtocol(ShippedProtocolPath(file)).value().warnings.empty()) << file;
}

TEST(ProtocolTest, ABlocksRequireWatchedOverridesTheStudysDefault) {
  nlohmann::json j = Demo();
  j["require_videos_watched"] = true;
  j["blocks"][1]["require_watched"] = false;
  const Protocol p = ParseProtocol(j.dump(), "p.json").value();
  EXPECT_FALSE(p.blocks[0].require_watched.has_value());
  EXPECT_EQ(p.blocks[1].require_watched, false);
  EXPECT_TRUE(p.require_videos_watched);
}

// "model": {"sigma": {"learn": true, "prior": {...}}} learns sigma; every mistake names its path.
TEST(ProtocolTest, ALearnedSigmaIsReadAndItsMistakesAreNamed) {
  nlohmann::json j = Demo();
  j["model"]["sigma"] = {{"learn", true},
                         {"prior", {{"kind", "log_uniform"}, {"min", 0.05}, {"max", 1.0}}}};
  const Protocol p = ParseProtocol(j.dump(), "p.json").value();
  ASSERT_TRUE(p.model.learned_sigma.has_value());
  EXPECT_EQ(*p.model.learned_sigma, (learner::SigmaPrior{0.05, 1.0}));
  EXPECT_FALSE(ParseProtocol(Demo().dump(), "p.json").value().model.learned_sigma.has_value());
  const std::vector<std::pair<nlohmann::json, std::string>> bad = {
      {{{"learn", false}}, "p.json: $.model.sigma: an object here learns sigma"},
      {{{"learn", true}}, "p.json: $.model.sigma: missing required field 'prior'"},
      {{{"learn", true}, {"prior", 0.3}}, "model.sigma.prior: expected an object"},
      {{{"learn", true}, {"prior", {{"kind", "normal"}, {"min", 0.1}, {"max", 1}}}},
       "model.sigma.prior.kind: only 'log_uniform'"},
      {{{"learn", true}, {"prior", {{"kind", "log_uniform"}, {"min", 0.5}, {"max", 0.2}}}},
       "model.sigma.prior: sigma prior max must be above min"},
      {{{"learn", true}, {"prior", {{"kind", "log_uniform"}, {"min", 0.1}}}},
       "model.sigma.prior: missing required field 'max'"},
      {{{"learn", true},
        {"prior", {{"kind", "log_uniform"}, {"min", 0.1}, {"max", 1}}},
        {"start", 0.3}},
       "model.sigma: unknown field 'start'"},
      {"0.35", "model.sigma: expected a number"}};
  for (const auto& [sigma, expected] : bad) {
    j["model"]["sigma"] = sigma;
    auto parsed = ParseProtocol(j.dump(), "p.json");
    ASSERT_FALSE(parsed.ok()) << sigma.dump();
    EXPECT_NE(parsed.status().message().find(expected), std::string::npos)
        << parsed.status().message();
  }
}

// "prior": "<block id>" on a learning block: resolved to the block's index; every mistake named.
TEST(ProtocolTest, ABlockMayContinueFromAnEarlierLearningBlock) {
  nlohmann::json j = Demo();  // blocks: scale_information, soft_information, validation
  j["blocks"][0]["prior"] = "soft_information";
  const Protocol p = ParseProtocol(j.dump(), "p.json").value();
  EXPECT_EQ(p.blocks[0].prior_index, 1);
  EXPECT_EQ(p.blocks[0].prior, "soft_information");
  EXPECT_EQ(p.blocks[1].prior_index, -1);
  EXPECT_EQ(NumBlockOrders(p), 3);  // of 3! orders, those with soft_information first
  const std::vector<std::tuple<int, nlohmann::json, std::string>> bad = {
      {0, "nothing", "$.blocks[0].prior: no block has the id 'nothing'"},
      {0, "scale_information", "$.blocks[0].prior: a block cannot continue from itself"},
      {0, "validation", "block 'validation' is a validation block"},
      {2, "scale_information", "$.blocks[2].prior: only a learning block continues"},
      {0, "", "$.blocks[0].prior: must name a block"},
      {0, 3, "$.blocks[0].prior: expected a string"}};
  for (const auto& [block, prior, expected] : bad) {
    nlohmann::json k = Demo();
    k["blocks"][block]["prior"] = prior;
    auto parsed = ParseProtocol(k.dump(), "p.json");
    ASSERT_FALSE(parsed.ok()) << prior.dump();
    EXPECT_NE(parsed.status().message().find(expected), std::string::npos)
        << parsed.status().message();
  }
  nlohmann::json fixed = Demo();
  fixed["block_order"] = "fixed";
  fixed["blocks"][0]["prior"] = "soft_information";
  auto later = ParseProtocol(fixed.dump(), "p.json");
  ASSERT_FALSE(later.ok());
  EXPECT_NE(later.status().message().find("comes after this block in the fixed block order"),
            std::string::npos);
  fixed["blocks"][0].erase("prior");
  fixed["blocks"][1]["prior"] = "scale_information";
  EXPECT_TRUE(ParseProtocol(fixed.dump(), "p.json").ok());
  nlohmann::json cycle = Demo();
  cycle["blocks"][0]["prior"] = "soft_information";
  cycle["blocks"][1]["prior"] = "scale_information";
  auto cyclic = ParseProtocol(cycle.dump(), "p.json");
  ASSERT_FALSE(cyclic.ok());
  EXPECT_NE(cyclic.status().message().find("form a cycle"), std::string::npos);
}

// "conditions": between-subject conditions, each a set of blocks; every mistake is named.
TEST(ProtocolTest, ConditionsAreReadAndTheirMistakesNamed) {
  nlohmann::json j = Demo();  // blocks: scale_information, soft_information, validation
  j["conditions"] = {{{"id", "scale"}, {"blocks", {"validation", "scale_information"}}},
                     {{"id", "soft"}, {"blocks", {"soft_information", "validation"}}}};
  const Protocol p = ParseProtocol(j.dump(), "p.json").value();
  ASSERT_EQ(p.conditions.size(), 2u);
  EXPECT_EQ(p.conditions[0].id, "scale");
  EXPECT_EQ(p.conditions[0].blocks, (std::vector<int>{0, 2}));  // in the protocol's order
  EXPECT_EQ(p.conditions[1].blocks, (std::vector<int>{1, 2}));
  EXPECT_TRUE(ParseProtocol(Demo().dump(), "p.json").value().conditions.empty());
  using Json = nlohmann::json;
  const Json scale = {{"id", "scale"}, {"blocks", {"scale_information", "validation"}}};
  const Json soft = {{"id", "soft"}, {"blocks", {"soft_information", "validation"}}};
  const std::vector<std::pair<Json, std::string>> bad = {
      {Json::array({scale}), "$.conditions: needs at least 2 conditions"},
      {Json::array({scale, scale}), "$.conditions[1].id: duplicate condition id 'scale'"},
      {Json::array({scale, {{"id", "x"}, {"blocks", {"nothing"}}}}),
       "$.conditions[1].blocks[0]: no block has the id 'nothing'"},
      {Json::array({scale, {{"id", "x"}, {"blocks", {"validation", "validation"}}}}),
       "$.conditions[1].blocks[1]: block 'validation' is listed twice"},
      {Json::array({scale, {{"id", "x"}, {"blocks", Json::array()}}}),
       "$.conditions[1].blocks: needs at least one block"},
      {Json::array({scale, {{"id", "x"}, {"blocks", {"validation"}}}}),
       "$.conditions: block 'soft_information' is in no condition"},
      {Json::array({scale, soft, {{"id", "y"}, {"block", {"validation"}}}}),
       "$.conditions[2]: unknown field 'block'"},
      {Json::array({scale, {{"blocks", {"soft_information"}}}}),
       "$.conditions[1]: missing required field 'id'"},
      {"scale", "$.conditions: expected an array"}};
  for (const auto& [conditions, expected] : bad) {
    j["conditions"] = conditions;
    auto parsed = ParseProtocol(j.dump(), "p.json");
    ASSERT_FALSE(parsed.ok()) << conditions.dump();
    EXPECT_NE(parsed.status().message().find(expected), std::string::npos)
        << parsed.status().message();
  }
  // A block with a prior needs its prior block in the same condition.
  j["blocks"][0]["prior"] = "soft_information";
  j["conditions"] = Json::array({scale, soft});
  auto split = ParseProtocol(j.dump(), "p.json");
  ASSERT_FALSE(split.ok());
  EXPECT_NE(split.status().message().find(
                "block 'scale_information' continues from block 'soft_information', which this "
                "condition does not have"),
            std::string::npos)
      << split.status().message();
}

TEST(ProtocolTest, ASeedIsReadExactly) {
  nlohmann::json j = Demo();
  for (const std::uint64_t seed :
       {std::uint64_t{0}, std::uint64_t{2021}, (std::uint64_t{1} << 53) - 1}) {
    j["seed"] = seed;
    auto p = ParseProtocol(j.dump(), "seeded.json");
    ASSERT_TRUE(p.ok()) << p.status().message();
    EXPECT_EQ(p->seed, seed);
  }
}

TEST(ProtocolTest, NotJsonAndMissingFile) {
  auto p = ParseProtocol("{\"study\": ", "broken.json");
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("broken.json: not valid JSON"), std::string::npos);
  // Found by fuzzing (tests/fuzz/regressions/protocol): a number too large for a double made the
  // JSON library throw an exception other than a parse error.
  auto huge = ParseProtocol("  55E455E4 ", "huge.json");
  ASSERT_FALSE(huge.ok());
  EXPECT_NE(huge.status().message().find("huge.json: not valid JSON"), std::string::npos);
  auto missing = LoadProtocol("/nonexistent/protocol.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("/nonexistent/protocol.json"), std::string::npos);
}

}  // namespace
}  // namespace scalestudy::study
