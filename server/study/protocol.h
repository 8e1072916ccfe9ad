// A study protocol: the study as data (oTree-style), loaded from study_protocols/*.json and
// validated at load. Errors name the JSON path ("$.blocks[1].feedback.epsilon: ...") and say what
// to do.
#ifndef SERVER_STUDY_PROTOCOL_H_
#define SERVER_STUDY_PROTOCOL_H_

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "base/status.h"
#include "learner/feature_scaling.h"
#include "learner/posterior.h"
#include "learner/sigma_prior.h"
#include "study/analysis_plan.h"
#include "vocabulary/step_kind.h"
#include "vocabulary/vocabulary.h"

namespace scalestudy::study {

// Where the trajectories come from: a features CSV and a folder of <id>.mp4 / <id>.jpg, made by
// the project (`generate`: the environment is generated and rendered there when missing) or given.
// Relative paths in a protocol file are resolved against the file's own folder.
struct TrajectorySource {
  std::string features;  // CSV path
  std::string videos;    // folder with <id>.mp4 and <id>.jpg
  // Generation, when the files are to be made: "driver" or "fetch" ("" = use the files as they
  // are).
  std::string generate_environment;
  int generate_size = 0;
  std::uint64_t generate_seed = 1;
  // "normalize": how each feature is rescaled once, when the set is loaded, before anything
  // learns from it (learner/feature_scaling.h). The default keeps the features as given.
  learner::FeatureScaling normalize = learner::FeatureScaling::kNone;
  // "descriptions": {"<id>": text}: an opt-in text alternative of a trajectory's video, given to
  // screen readers with it (the ids are checked against the set when the study starts). A
  // description can bias a comparison: docs/operations.md, section 2.
  std::map<std::string, std::string> descriptions;
};

struct ModelOptions {
  double sigma = 0.1;  // fixed noise level (unused when learned_sigma is set)
  // "sigma": {"learn": true, "prior": {"kind": "log_uniform", "min": .., "max": ..}}: sigma is
  // learned online, a parameter of each posterior with this prior.
  std::optional<learner::SigmaPrior> learned_sigma;
  learner::SamplerOptions sampler;
  std::string alpha_prior = "uniform";
};

struct Consent {
  std::string version;
  std::string text;
};

struct QuizQuestion {
  std::string id;
  std::string question;
  std::vector<std::string> options;
  int correct = 0;  // index into options
  // One line shown when this question was answered wrongly: why the right answer is right.
  std::string explanation;
};

// A field of the preference form or the post-survey.
struct FormField {
  std::string id;
  std::string label;
  FormFieldType type = FormFieldType::kText;
  bool required = true;
  std::vector<std::string> options;  // kChoice: the choices; kLikert: the point labels
  int max_length = 1000;             // kText
  double min = 0, max = 0;           // kNumber
};

struct FeedbackType {
  FeedbackKind kind = FeedbackKind::kScale;
  double epsilon = 0.1;  // 1 for soft choice
  // Slider end and centre labels (scale) or button labels (soft choice: A, equal, B).
  std::string label_a = "Strongly prefer A";
  std::string label_neutral = "No preference";
  std::string label_b = "Strongly prefer B";
  double slider_start = 0.0;  // on the epsilon grid
  // The page takes no answer until the query has been on screen this long and both videos have
  // started (a double click cannot answer the next question unseen). In [0, 60000], and at
  // least the protocol's min_answer_ms.
  int min_exposure_ms = 1000;
};

// An attention check in a block (Prolific's "fair" checks): a pair shown exactly like the block's
// queries, after `after_query` of them, whose right answer is known: two identical trajectories
// ("equal") or a clearly dominated pair ("a" or "b"). Never used for learning; stored with
// whether it was passed (the answer prefers the expected side; "equal": |value| <= tolerance,
// or the About-equal button).
struct AttentionCheck {
  int after_query = 1;  // in [1, the block's queries]
  std::string a, b;     // trajectory ids of the set (checked when the study starts)
  AttentionExpectation expect = AttentionExpectation::kEqual;
  // "equal" only: how far from the centre an honest slider answer may land. At the paper's
  // sigma of 0.35 an honest answer to two identical videos is off by more than 0.2 about half of
  // the time (`simulate --protocol` predicts each check's pass rate). In [0, 1].
  double tolerance = 0.2;
};

// A step kind's own part of a block (its block_key's value, study/steps/step_type.h), read by
// the kind and used only by it: the kind's file defines the derived type.
struct StepFragment {
  virtual ~StepFragment() = default;
};

struct Block {
  std::string id;
  BlockRole role = BlockRole::kLearning;
  FeedbackType feedback;
  Algorithm algorithm = Algorithm::kInformationGain;  // learning blocks; validation: kRandom
  int queries = 10;
  std::vector<AttentionCheck> attention_checks;  // in the order shown
  // Whether the answer waits until both videos played to their end; unset: the protocol's
  // require_videos_watched.
  std::optional<bool> require_watched;
  // "prior": "<block id>": this learning block's posterior continues from that learning block's
  // final posterior (its answers stay in this block's posterior, each under its own feedback
  // model), so a study can learn from soft choices and then scale answers in one posterior. The
  // prior block comes earlier in every participant's block order. -1 / "": from the prior.
  std::string prior;
  int prior_index = -1;
  // The fragments of step kinds that keep theirs to themselves (practice), by kind.
  std::map<StepKind, std::shared_ptr<const StepFragment>> fragments;
};

// A between-subject condition (protocol "conditions"): the blocks its participants answer, as
// indices in the protocol's block order; the block order is counterbalanced within it.
struct Condition {
  std::string id;
  std::vector<int> blocks;
  // Texts its participants read instead of the study's: "instructions", and "survey_labels"
  // ({"<post_survey field id>": question}), so that a field keeps its id (and is compared across
  // conditions) while its question names the condition's feedback.
  std::optional<std::string> instructions;
  std::map<std::string, std::string> survey_labels;
};

struct Rating {
  std::string statement = "The displayed trajectory fits my preferences on the task.";
  // One sentence above the video: what the participant is looking at.
  std::string explanation =
      "This video shows what the robot learned from your answers in the last part: the "
      "behaviour it now believes you prefer.";
  std::vector<std::string> labels = {"Strongly disagree", "Disagree", "Neutral", "Agree",
                                     "Strongly agree"};
};

// Where a participant is sent at the end: a code to enter on the recruitment site and, optionally,
// a redirect there.
struct ExitCode {
  std::string code;
  // Optional; may use {code}, {prolific_pid}, {study_id}, {session_id}.
  std::string redirect_url_template;
};

struct Completion : ExitCode {
  // "declined": Prolific's screen-out: the code and redirect of a participant who declined
  // consent (none: only a thank-you).
  std::optional<ExitCode> declined;
};

// The largest study seed: 2^53 - 1, exact in every JSON reader.
inline constexpr std::uint64_t kMaxStudySeed = (std::uint64_t{1} << 53) - 1;

struct Protocol {
  std::string study_id;
  std::string title;
  // The participant pages' language (message_catalog.h: "en", "de", "es", "zh-Hans", "ar"): their
  // own words, <html lang> and dir, and the defaults of the texts below that the file leaves out.
  std::string language = "en";
  TrajectorySource trajectories;
  ModelOptions model;
  Consent consent;
  std::string instructions;
  std::vector<QuizQuestion> quiz;
  std::vector<FormField> preference_form;
  std::vector<Block> blocks;
  // Empty: one condition with every block (within-subject, today's default).
  std::vector<Condition> conditions;
  bool randomize_block_order = true;    // balanced across participants
  bool require_videos_watched = false;  // the default of each block's require_watched
  // The server refuses (409) an answer to a query that arrives sooner than this after the query
  // was first served, by its own clock; nothing is stored. In [0, 60000].
  int min_answer_ms = 300;
  // The study's seed: when set, each participant's learning and validation seed is derived from
  // it and the participant's position in registration order (its counterbalance slot), so the
  // same answers give the same queries in another run; `serve --seed` replaces it. Unset: every
  // participant's seed is random. In [0, 2^53 - 1] (exact in every JSON reader).
  std::optional<std::uint64_t> seed;  // in [0, kMaxStudySeed]
  Rating rating;
  std::vector<FormField> post_survey;
  Completion completion;
  std::optional<int> participant_cap;
  // "participants.max_minutes": registration to completion at most this long (Prolific's maximum
  // time); a participant past it is timed out (status timed_out), their slot given to the next
  // registration, and nothing more of theirs is stored. Unset: no limit.
  std::optional<int> max_minutes;
  bool open = true;
  bool store_recruitment_ids = true;
  bool store_user_agent = false;
  // Participants may withdraw and have every row of theirs deleted (a button on every page).
  bool allow_withdrawal = false;
  // "analysis": the planned comparisons and exclusion rules (analysis_plan.h); unset: `analyze`
  // compares every pair and excludes only previews.
  std::optional<AnalysisPlan> analysis;

  std::string source_text;  // the protocol file as read (stored with the study)
  std::string source_dir;   // the folder its relative paths were resolved against
  // What is valid but probably a mistake, each naming its JSON path (texts that say "left" or
  // "right" instead of {A} and {B}). check-protocol and serve print them.
  std::vector<std::string> warnings;
};

// The texts a participant in between-subject condition `condition` (none: the study has no
// conditions) reads: the condition's own where it has them, else the study's.
const std::string& InstructionsOf(const Protocol& protocol,
                                  const std::optional<std::string>& condition);
std::vector<FormField> PostSurveyOf(const Protocol& protocol,
                                    const std::optional<std::string>& condition);

// Parses and validates `json_text`; `source` names the file in error messages; relative paths
// are resolved against `base_dir`.
base::StatusOr<Protocol> ParseProtocol(std::string_view json_text, std::string_view source,
                                       const std::string& base_dir = ".");
base::StatusOr<Protocol> LoadProtocol(const std::string& path);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_PROTOCOL_H_
