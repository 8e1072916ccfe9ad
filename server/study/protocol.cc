#include "study/protocol.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "learner/slider_scale.h"
#include "study/analysis_plan_parser.h"
#include "study/message_catalog.h"
#include "study/protocol_node.h"
#include "study/step_plan.h"
#include "study/steps/step_type.h"

namespace scalestudy::study {
namespace {

using base::Status;
using nlohmann::json;
using protocol_parsing::Node;

std::string Resolve(const std::string& base_dir, const std::string& path) {
  if (path.empty() || std::filesystem::path(path).is_absolute()) return path;
  return (std::filesystem::path(base_dir) / path).lexically_normal().string();
}

// The default text `key` of the protocol's language (message_catalog.h).
std::string DefaultText(const std::string& language, const char* key) {
  return CatalogText(language, key).get<std::string>();
}

Status ParseFeedback(const Node& f, FeedbackType& out, const std::string& language) {
  SCALESTUDY_RETURN_IF_ERROR(f.ExpectObject());
  SCALESTUDY_RETURN_IF_ERROR(f.OnlyKeys({"type", "epsilon", "label_a", "label_neutral", "label_b",
                                         "slider_start", "min_exposure_ms"}));
  SCALESTUDY_RETURN_IF_ERROR(f.ReadWord(out.kind, "type", true, ParseFeedbackKind));
  if (out.kind == FeedbackKind::kScale) {
    out.epsilon = 0.1;
    out.label_a = DefaultText(language, "protocol.label_a");
    out.label_neutral = DefaultText(language, "protocol.label_neutral");
    out.label_b = DefaultText(language, "protocol.label_b");
    SCALESTUDY_RETURN_IF_ERROR(f.Read(out.epsilon, "epsilon", false));
    if (auto scale = learner::SliderScale::Create(out.epsilon); !scale.ok()) {
      return f["epsilon"].Error(scale.status().message() + "; use a step that divides 2, e.g. 0.1");
    }
  } else {
    out.epsilon = 1.0;
    out.label_a = DefaultText(language, "protocol.choice_a");
    out.label_neutral = DefaultText(language, "protocol.choice_neutral");
    out.label_b = DefaultText(language, "protocol.choice_b");
    if (f.Has("epsilon")) return f["epsilon"].Error("soft choice has no epsilon (it is 1)");
  }
  SCALESTUDY_RETURN_IF_ERROR(f.ReadText(out.label_a, "label_a", false));
  SCALESTUDY_RETURN_IF_ERROR(f.ReadText(out.label_neutral, "label_neutral", false));
  SCALESTUDY_RETURN_IF_ERROR(f.ReadText(out.label_b, "label_b", false));
  SCALESTUDY_RETURN_IF_ERROR(f.Read(out.slider_start, "slider_start", false));
  if (learner::SliderScale::Scale(out.epsilon).LevelIndexOf(out.slider_start) < 0) {
    return f.Error("slider_start must be a level of the slider (-1 .. 1 in steps of epsilon)");
  }
  SCALESTUDY_RETURN_IF_ERROR(f.Read(out.min_exposure_ms, "min_exposure_ms", false));
  if (out.min_exposure_ms < 0 || out.min_exposure_ms > 60000)
    return f["min_exposure_ms"].Error("must be in [0, 60000] milliseconds");
  return Status::Ok();
}

// One parser per top-level key; each reads root[key] (present unless the key is optional and
// absent) into the protocol.
Status ParseStudy(const Node& study, Protocol& p) {
  SCALESTUDY_RETURN_IF_ERROR(study.ExpectObject());
  SCALESTUDY_RETURN_IF_ERROR(study.OnlyKeys({"id", "title"}));
  SCALESTUDY_RETURN_IF_ERROR(study.Read(p.study_id, "id", true));
  SCALESTUDY_RETURN_IF_ERROR(study.Read(p.title, "title", true));
  for (char c : p.study_id) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-')
      return study["id"].Error("use only letters, digits, '_' and '-' (it appears in URLs)");
  }
  return Status::Ok();
}

Status ParseTrajectories(const Node& t, Protocol& p, const std::string& base_dir) {
  SCALESTUDY_RETURN_IF_ERROR(t.ExpectObject());
  SCALESTUDY_RETURN_IF_ERROR(
      t.OnlyKeys({"features", "videos", "normalize", "generate", "descriptions"}));
  SCALESTUDY_RETURN_IF_ERROR(t.Read(p.trajectories.features, "features", true));
  SCALESTUDY_RETURN_IF_ERROR(t.Read(p.trajectories.videos, "videos", true));
  SCALESTUDY_RETURN_IF_ERROR(
      t.ReadWord(p.trajectories.normalize, "normalize", false, learner::ParseFeatureScaling));
  p.trajectories.features = Resolve(base_dir, p.trajectories.features);
  p.trajectories.videos = Resolve(base_dir, p.trajectories.videos);
  if (t.Has("descriptions")) {  // {"<trajectory id>": "what its video shows", ...}
    const Node d = t["descriptions"];
    SCALESTUDY_RETURN_IF_ERROR(d.ExpectObject());
    for (const auto& [id, unused] : d.value().items()) {
      std::string text;
      SCALESTUDY_RETURN_IF_ERROR(d.Read(text, id, true));
      if (text.empty() || text.size() > 500)
        return d[id].Error("a description of 1 to 500 characters");
      p.trajectories.descriptions[id] = text;
    }
  }
  if (!t.Has("generate")) return Status::Ok();
  const Node g = t["generate"];
  SCALESTUDY_RETURN_IF_ERROR(g.ExpectObject());
  SCALESTUDY_RETURN_IF_ERROR(g.OnlyKeys({"environment", "n", "seed"}));
  SCALESTUDY_RETURN_IF_ERROR(g.Read(p.trajectories.generate_environment, "environment", true));
  if (p.trajectories.generate_environment != "driver" &&
      p.trajectories.generate_environment != "fetch")
    return g["environment"].Error("expected driver or fetch");
  int seed = 1;
  SCALESTUDY_RETURN_IF_ERROR(g.Read(p.trajectories.generate_size, "n", true));
  SCALESTUDY_RETURN_IF_ERROR(g.Read(seed, "seed", false));
  p.trajectories.generate_seed = static_cast<std::uint64_t>(seed);
  if (p.trajectories.generate_size < 2) return g["n"].Error("needs at least 2 trajectories");
  // The Fetch set is balanced over its 12 drink x route x orientation cells
  // (environments/fetch.h: GenerateFetchSet), so its generator takes only such sizes.
  const int n = p.trajectories.generate_size;
  if (p.trajectories.generate_environment == "fetch" && (n < 12 || n > 192 || n % 12 != 0))
    return g["n"].Error("the fetch set needs a multiple of 12 in [12, 192] (e.g. " +
                        std::to_string(std::clamp((n + 6) / 12 * 12, 12, 192)) + "), got " +
                        std::to_string(n));
  return Status::Ok();
}

// "sigma": {"learn": true, "prior": {"kind": "log_uniform", "min": 0.05, "max": 1.0}}.
Status ParseLearnedSigma(const Node& sigma, Protocol& p) {
  SCALESTUDY_RETURN_IF_ERROR(sigma.OnlyKeys({"learn", "prior"}));
  bool learn = false;
  SCALESTUDY_RETURN_IF_ERROR(sigma.Read(learn, "learn"));
  if (!learn)
    return sigma.Error(
        "an object here learns sigma: give \"learn\": true and a prior, or a number for a "
        "fixed sigma");
  if (!sigma.Has("prior"))
    return sigma.Error(
        "missing required field 'prior' ({\"kind\": \"log_uniform\", \"min\": .., \"max\": ..})");
  const Node prior = sigma["prior"];
  SCALESTUDY_RETURN_IF_ERROR(prior.ExpectObject());
  SCALESTUDY_RETURN_IF_ERROR(prior.OnlyKeys({"kind", "min", "max"}));
  std::string kind;
  learner::SigmaPrior range;
  SCALESTUDY_RETURN_IF_ERROR(prior.Read(kind, "kind", true));
  if (kind != "log_uniform") return prior["kind"].Error("only 'log_uniform' is available");
  SCALESTUDY_RETURN_IF_ERROR(prior.Read(range.min, "min", true));
  SCALESTUDY_RETURN_IF_ERROR(prior.Read(range.max, "max", true));
  if (Status s = range.Validate(); !s.ok()) return prior.Error(s.message());
  p.model.learned_sigma = range;
  return Status::Ok();
}

Status ParseModel(const Node& m, Protocol& p) {
  SCALESTUDY_RETURN_IF_ERROR(m.ExpectObject());
  SCALESTUDY_RETURN_IF_ERROR(m.OnlyKeys({"sigma", "samples", "burn_in", "thinning", "step_size",
                                         "adapt_step", "move_sweeps", "alpha_prior"}));
  if (m.Has("sigma") && m["sigma"].value().is_object()) {
    SCALESTUDY_RETURN_IF_ERROR(ParseLearnedSigma(m["sigma"], p));
  } else {
    SCALESTUDY_RETURN_IF_ERROR(m.Read(p.model.sigma, "sigma", false));
  }
  SCALESTUDY_RETURN_IF_ERROR(m.Read(p.model.sampler.num_samples, "samples", false));
  SCALESTUDY_RETURN_IF_ERROR(m.Read(p.model.sampler.burn_in, "burn_in", false));
  SCALESTUDY_RETURN_IF_ERROR(m.Read(p.model.sampler.thinning, "thinning", false));
  SCALESTUDY_RETURN_IF_ERROR(m.Read(p.model.sampler.step_size, "step_size", false));
  SCALESTUDY_RETURN_IF_ERROR(m.Read(p.model.sampler.adapt_step, "adapt_step"));
  SCALESTUDY_RETURN_IF_ERROR(m.Read(p.model.sampler.move_sweeps, "move_sweeps", false));
  SCALESTUDY_RETURN_IF_ERROR(m.Read(p.model.alpha_prior, "alpha_prior", false));
  if (!(p.model.sigma >= 1e-3 && p.model.sigma <= 100))
    return m.Error("sigma must be in [0.001, 100]");
  if (p.model.alpha_prior != "uniform")
    return m["alpha_prior"].Error("only 'uniform' is available");
  if (auto s = p.model.sampler.Validate(); !s.ok()) return m.Error(s.message());
  return Status::Ok();
}

Status ParseBlock(const Node& b, Block& block, const std::string& language) {
  SCALESTUDY_RETURN_IF_ERROR(b.ExpectObject());
  std::vector<const char*> keys = {
      "id", "role", "feedback", "algorithm", "queries", "require_watched", "prior"};
  for (const StepType* type : StepTypes())
    if (const char* key = type->block_key()) keys.push_back(key);
  SCALESTUDY_RETURN_IF_ERROR(b.OnlyKeys(keys));
  SCALESTUDY_RETURN_IF_ERROR(b.Read(block.id, "id", true));
  SCALESTUDY_RETURN_IF_ERROR(b.ReadWord(block.role, "role", false, ParseBlockRole));
  SCALESTUDY_RETURN_IF_ERROR(b.Read(block.queries, "queries", true));
  if (block.queries < 1 || block.queries > 200) return b["queries"].Error("must be in [1, 200]");
  if (!b.Has("feedback"))
    return b.Error("missing required field 'feedback' ({\"type\": \"scale\" | \"soft_choice\"})");
  SCALESTUDY_RETURN_IF_ERROR(ParseFeedback(b["feedback"], block.feedback, language));
  if (block.role == BlockRole::kLearning) {
    SCALESTUDY_RETURN_IF_ERROR(b.ReadWord(block.algorithm, "algorithm", true, ParseAlgorithm));
  } else {
    block.algorithm = Algorithm::kRandom;
    if (b.Has("algorithm"))
      return b["algorithm"].Error("validation blocks are random pairs; remove 'algorithm'");
  }
  for (const StepType* type : StepTypes()) {  // the step kinds' fragments (step_type.h)
    const char* key = type->block_key();
    if (key && b.Has(key)) SCALESTUDY_RETURN_IF_ERROR(type->ParseBlockFragment(b[key], block));
  }
  if (b.Has("require_watched")) {
    bool required = false;
    SCALESTUDY_RETURN_IF_ERROR(b.Read(required, "require_watched"));
    block.require_watched = required;
  }
  SCALESTUDY_RETURN_IF_ERROR(b.Read(block.prior, "prior", false));
  if (b.Has("prior") && block.prior.empty()) return b["prior"].Error("must name a block");
  return Status::Ok();
}

// "conditions": [{"id": "scale_info", "blocks": ["scale_information", "validation"]}, ...]:
// between-subject conditions, each a non-empty set of distinct blocks; every block in one at
// least, and a block with a prior only where its prior block is too.
// A condition's own instructions and survey questions (read after the post_survey).
Status ParseConditionTexts(const Node& n, const Protocol& p, Condition& condition) {
  if (n.Has("instructions")) {
    condition.instructions.emplace();
    SCALESTUDY_RETURN_IF_ERROR(n.ReadText(*condition.instructions, "instructions", true));
  }
  if (!n.Has("survey_labels")) return Status::Ok();
  const Node labels = n["survey_labels"];
  SCALESTUDY_RETURN_IF_ERROR(labels.ExpectObject());
  for (const auto& item : labels.value().items()) {
    const std::string id = item.key();  // not a structured binding: clang 14 cannot capture one
    const bool known = std::any_of(p.post_survey.begin(), p.post_survey.end(),
                                   [&](const FormField& f) { return f.id == id; });
    if (!known) return labels.Error("no post_survey field has the id '" + id + "'");
    SCALESTUDY_RETURN_IF_ERROR(labels.ReadText(condition.survey_labels[id], id, true));
  }
  return Status::Ok();
}

Status ParseConditions(const Node& conditions, Protocol& p) {
  SCALESTUDY_RETURN_IF_ERROR(conditions.ExpectArray());
  if (conditions.value().size() < 2)
    return conditions.Error("needs at least 2 conditions (remove it for a within-subject study)");
  std::set<std::string> ids;
  std::vector<bool> used(p.blocks.size(), false);
  for (size_t c = 0; c < conditions.value().size(); ++c) {
    const Node n = conditions.At(c);
    SCALESTUDY_RETURN_IF_ERROR(n.ExpectObject());
    SCALESTUDY_RETURN_IF_ERROR(n.OnlyKeys({"id", "blocks", "instructions", "survey_labels"}));
    Condition condition;
    SCALESTUDY_RETURN_IF_ERROR(n.Read(condition.id, "id", true));
    SCALESTUDY_RETURN_IF_ERROR(ParseConditionTexts(n, p, condition));
    if (!ids.insert(condition.id).second)
      return n["id"].Error("duplicate condition id '" + condition.id + "'");
    std::vector<std::string> names;
    SCALESTUDY_RETURN_IF_ERROR(n.ReadStrings(names, "blocks", true));
    if (names.empty()) return n["blocks"].Error("needs at least one block");
    for (size_t i = 0; i < names.size(); ++i) {
      const auto found = std::find_if(p.blocks.begin(), p.blocks.end(),
                                      [&](const Block& b) { return b.id == names[i]; });
      if (found == p.blocks.end())
        return n["blocks"].At(i).Error("no block has the id '" + names[i] + "'");
      const int index = static_cast<int>(found - p.blocks.begin());
      if (std::find(condition.blocks.begin(), condition.blocks.end(), index) !=
          condition.blocks.end())
        return n["blocks"].At(i).Error("block '" + names[i] + "' is listed twice");
      condition.blocks.push_back(index);
      used[static_cast<size_t>(index)] = true;
    }
    std::sort(condition.blocks.begin(), condition.blocks.end());  // the protocol's order
    for (int index : condition.blocks) {
      const int prior = p.blocks[static_cast<size_t>(index)].prior_index;
      if (prior >= 0 && std::find(condition.blocks.begin(), condition.blocks.end(), prior) ==
                            condition.blocks.end())
        return n["blocks"].Error(
            "block '" + p.blocks[static_cast<size_t>(index)].id + "' continues from block '" +
            p.blocks[static_cast<size_t>(prior)].id + "', which this condition does not have");
    }
    p.conditions.push_back(std::move(condition));
  }
  for (size_t b = 0; b < p.blocks.size(); ++b)
    if (!used[b])
      return conditions.Error("block '" + p.blocks[b].id +
                              "' is in no condition: no participant would answer it");
  return Status::Ok();
}

// Each block's "prior" names another learning block that every block order puts before it.
Status ResolvePriors(const Node& blocks, Protocol& p) {
  bool any = false;
  for (size_t i = 0; i < p.blocks.size(); ++i) {
    Block& block = p.blocks[i];
    if (block.prior.empty()) continue;
    any = true;
    const Node at = blocks.At(i)["prior"];
    const auto found = std::find_if(p.blocks.begin(), p.blocks.end(),
                                    [&](const Block& b) { return b.id == block.prior; });
    if (found == p.blocks.end()) return at.Error("no block has the id '" + block.prior + "'");
    const int j = static_cast<int>(found - p.blocks.begin());
    if (j == static_cast<int>(i)) return at.Error("a block cannot continue from itself");
    if (block.role != BlockRole::kLearning)
      return at.Error("only a learning block continues from another block's posterior");
    if (found->role != BlockRole::kLearning)
      return at.Error("block '" + block.prior + "' is a validation block: it learns no posterior");
    if (!p.randomize_block_order && j > static_cast<int>(i))
      return at.Error("block '" + block.prior +
                      "' comes after this block in the fixed block order: list it earlier");
    block.prior_index = j;
  }
  if (!any || !p.randomize_block_order) return Status::Ok();
  if (p.blocks.size() > kMaxBlocksWithPriors)
    return blocks.Error("a balanced block order with priors is limited to " +
                        std::to_string(kMaxBlocksWithPriors) +
                        " blocks (use \"block_order\": \"fixed\")");
  if (NumBlockOrders(p) == 0)
    return blocks.Error(
        "the blocks' priors form a cycle: no block order puts each after its prior");
  return Status::Ok();
}

Status ParseBlocks(const Node& blocks, Protocol& p) {
  SCALESTUDY_RETURN_IF_ERROR(blocks.ExpectArray());
  if (blocks.value().empty()) return blocks.Error("needs at least one block");
  std::set<std::string> ids;
  for (size_t i = 0; i < blocks.value().size(); ++i) {
    Block block;
    SCALESTUDY_RETURN_IF_ERROR(ParseBlock(blocks.At(i), block, p.language));
    if (!ids.insert(block.id).second)
      return blocks.At(i)["id"].Error("duplicate block id '" + block.id + "'");
    p.blocks.push_back(std::move(block));
  }
  return Status::Ok();
}

Status ParseBlockOrder(const Node& root, Protocol& p) {
  if (!root.Has("block_order")) return Status::Ok();
  const json& order = root["block_order"].value();
  if (order != "balanced" && order != "fixed")
    return root["block_order"].Error(
        "expected \"balanced\" (every order equally often) or \"fixed\" (the blocks' order)");
  p.randomize_block_order = order == "balanced";
  return Status::Ok();
}

// min_answer_ms, and each block's min_exposure_ms against it.
Status ParseMinAnswerMs(const Node& root, Protocol& p) {
  SCALESTUDY_RETURN_IF_ERROR(root.Read(p.min_answer_ms, "min_answer_ms", false));
  if (p.min_answer_ms < 0 || p.min_answer_ms > 60000)
    return root["min_answer_ms"].Error("must be in [0, 60000] milliseconds");
  for (size_t i = 0; i < p.blocks.size(); ++i) {
    if (p.blocks[i].feedback.min_exposure_ms < p.min_answer_ms)
      return root["blocks"].At(i)["feedback"].Error(
          "min_exposure_ms (" + std::to_string(p.blocks[i].feedback.min_exposure_ms) +
          ") is below min_answer_ms (" + std::to_string(p.min_answer_ms) +
          "): the page would take answers the server refuses; raise min_exposure_ms");
  }
  return Status::Ok();
}

Status ParseSeed(const Node& seed, Protocol& p) {
  if (!seed.value().is_number_unsigned() || seed.value().get<std::uint64_t>() > kMaxStudySeed)
    return seed.Error("expected an integer in [0, " + std::to_string(kMaxStudySeed) + "]");
  p.seed = seed.value().get<std::uint64_t>();
  return Status::Ok();
}

Status ParseParticipants(const Node& pp, Protocol& p) {
  SCALESTUDY_RETURN_IF_ERROR(pp.ExpectObject());
  SCALESTUDY_RETURN_IF_ERROR(pp.OnlyKeys({"cap", "open", "store_recruitment_ids",
                                          "store_user_agent", "allow_withdrawal", "max_minutes"}));
  if (pp.Has("max_minutes")) {
    int minutes = 0;
    SCALESTUDY_RETURN_IF_ERROR(pp.Read(minutes, "max_minutes", true));
    if (minutes < 1 || minutes > 7 * 24 * 60)
      return pp["max_minutes"].Error(
          "must be in [1, 10080] minutes (or leave it out for no limit)");
    p.max_minutes = minutes;
  }
  if (pp.Has("cap")) {
    int cap = 0;
    SCALESTUDY_RETURN_IF_ERROR(pp.Read(cap, "cap", true));
    if (cap < 1) return pp["cap"].Error("must be at least 1 (or leave it out for no cap)");
    p.participant_cap = cap;
  }
  SCALESTUDY_RETURN_IF_ERROR(pp.Read(p.open, "open"));
  SCALESTUDY_RETURN_IF_ERROR(pp.Read(p.store_recruitment_ids, "store_recruitment_ids"));
  SCALESTUDY_RETURN_IF_ERROR(pp.Read(p.store_user_agent, "store_user_agent"));
  return pp.Read(p.allow_withdrawal, "allow_withdrawal");
}

// "language": a language of the pages' catalogs; the texts the protocol leaves out default to
// that language's (the step kinds' here: StepType::ApplyDefaults; the feedback labels with their
// block).
Status ParseLanguage(const Node& root, Protocol& p) {
  SCALESTUDY_RETURN_IF_ERROR(root.Read(p.language, "language", false));
  if (!HasCatalog(p.language)) {
    std::string known;
    for (const std::string& language : CatalogLanguages())
      known += (known.empty() ? "" : ", ") + language;
    return root["language"].Error("unknown language '" + p.language + "' (the pages speak " +
                                  known + "; web/i18n/ has a file per language)");
  }
  for (const StepType* type : StepTypes()) type->ApplyDefaults(p);
  return Status::Ok();
}

Status ParseRoot(const Node& root, Protocol& p, const std::string& base_dir) {
  SCALESTUDY_RETURN_IF_ERROR(root.ExpectObject());
  // The top-level keys in the order they are read (min_answer_ms after the blocks it checks),
  // whether each is required (with the hint its error gives), and its parser.
  struct Key {
    const char* name;
    const char* required;  // null: optional; else the hint of the "missing" error
    std::function<Status(const Node&)> parse;
    bool even_if_absent = false;  // checks what other keys gave (min_answer_ms's default)
  };
  std::vector<Key> keys = {
      {"language", nullptr, [&](const Node&) { return ParseLanguage(root, p); }, true},
      {"study", "{\"id\", \"title\"}", [&](const Node& n) { return ParseStudy(n, p); }},
      {"trajectories", "", [&](const Node& n) { return ParseTrajectories(n, p, base_dir); }},
      {"model", nullptr, [&](const Node& n) { return ParseModel(n, p); }},
  };
  for (const StepType* type : StepTypes())  // the step kinds' sections (step_type.h)
    if (const std::optional<ProtocolSection> section = type->section())
      keys.push_back({section->key, section->required,
                      [&p, type](const Node& n) { return type->ParseSection(n, p); }});
  const Key rest[] = {
      {"blocks", "the query blocks", [&](const Node& n) { return ParseBlocks(n, p); }},
      {"block_order", nullptr, [&](const Node&) { return ParseBlockOrder(root, p); }},
      {"blocks", nullptr, [&](const Node& n) { return ResolvePriors(n, p); }},
      {"conditions", nullptr, [&](const Node& n) { return ParseConditions(n, p); }},
      {"require_videos_watched", nullptr,
       [&](const Node&) { return root.Read(p.require_videos_watched, "require_videos_watched"); }},
      {"min_answer_ms", nullptr, [&](const Node&) { return ParseMinAnswerMs(root, p); }, true},
      {"seed", nullptr, [&](const Node& n) { return ParseSeed(n, p); }},
      {"participants", nullptr, [&](const Node& n) { return ParseParticipants(n, p); }},
      {"analysis", nullptr,
       [&](const Node& n) { return ParseAnalysisPlan(n, p, p.analysis.emplace()); }},
  };
  keys.insert(keys.end(), std::begin(rest), std::end(rest));
  std::vector<const char*> names;
  for (const Key& key : keys)
    if (std::none_of(names.begin(), names.end(),
                     [&](const char* name) { return std::string_view(name) == key.name; }))
      names.push_back(key.name);
  SCALESTUDY_RETURN_IF_ERROR(root.OnlyKeys(names));
  for (const Key& key : keys) {
    if (!root.Has(key.name) && !key.even_if_absent) {
      if (key.required == nullptr) continue;
      return root.Error(std::string("missing required field '") + key.name + "'" +
                        (*key.required ? std::string(" (") + key.required + ")" : ""));
    }
    SCALESTUDY_RETURN_IF_ERROR(key.parse(root.Has(key.name) ? root[key.name] : root));
  }
  return Status::Ok();
}

}  // namespace

namespace {
const Condition* FindCondition(const Protocol& protocol,
                               const std::optional<std::string>& condition) {
  if (!condition) return nullptr;
  for (const Condition& c : protocol.conditions)
    if (c.id == *condition) return &c;
  return nullptr;
}
}  // namespace

const std::string& InstructionsOf(const Protocol& protocol,
                                  const std::optional<std::string>& condition) {
  const Condition* c = FindCondition(protocol, condition);
  return c && c->instructions ? *c->instructions : protocol.instructions;
}

std::vector<FormField> PostSurveyOf(const Protocol& protocol,
                                    const std::optional<std::string>& condition) {
  std::vector<FormField> fields = protocol.post_survey;
  if (const Condition* c = FindCondition(protocol, condition))
    for (FormField& f : fields)
      if (auto it = c->survey_labels.find(f.id); it != c->survey_labels.end()) f.label = it->second;
  return fields;
}

base::StatusOr<Protocol> ParseProtocol(std::string_view json_text, std::string_view source,
                                       const std::string& base_dir) {
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::exception& e) {  // parse errors, and numbers out of range (found by fuzzing)
    return Status::Error(std::string(source) + ": not valid JSON: " + e.what());
  }
  Protocol protocol;
  if (Status s = ParseRoot(Node(root, "$", &protocol.warnings), protocol, base_dir); !s.ok()) {
    return Status::Error(std::string(source) + ": " + s.message());
  }
  protocol.source_text = std::string(json_text);
  protocol.source_dir = base_dir;
  for (std::string& warning : protocol.warnings) warning = std::string(source) + ": " + warning;
  return protocol;
}

base::StatusOr<Protocol> LoadProtocol(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error(path + ": cannot open the protocol file");
  std::stringstream text;
  text << in.rdbuf();
  return ParseProtocol(text.str(), path, std::filesystem::path(path).parent_path().string());
}

}  // namespace scalestudy::study
