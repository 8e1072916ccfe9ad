#include "study/study_files.h"

#include <cstdio>
#include <filesystem>

#include "learner/feature_scaling.h"
#include "media/clip_check.h"
#include "study/steps/step_type.h"
#include "study/study_learner.h"

namespace scalestudy::study {
namespace {

// The first few trajectories whose video or poster is missing.
std::vector<std::string> MissingMedia(const learner::TrajectorySet& set, const std::string& dir) {
  std::vector<std::string> missing;
  for (const std::string& id : set.ids()) {
    for (const char* extension : {".mp4", ".jpg"}) {
      if (!std::filesystem::is_regular_file(dir + "/" + id + extension))
        missing.push_back(dir + "/" + id + extension);
    }
  }
  return missing;
}

// "30 trajectories: t00, t01, t02, ..., t29": enough of the set's ids to see what they look like.
std::string IdsOf(const learner::TrajectorySet& set) {
  const std::vector<std::string>& ids = set.ids();
  std::string text = std::to_string(ids.size()) + " trajectories: ";
  for (size_t i = 0; i < ids.size() && i < 5; ++i) text += (i ? ", " : "") + ids[i];
  if (ids.size() > 6) text += ", ...";
  if (ids.size() > 5) text += ", " + ids.back();
  return text;
}

// Every trajectory id the protocol names is in the set.
base::Status CheckTrajectoryIds(const Protocol& protocol, const learner::TrajectorySet& set,
                                const std::string& path) {
  for (const auto& [id, unused] : protocol.trajectories.descriptions) {
    if (set.IndexOf(id) >= 0) continue;
    return base::Status::InvalidArgument(
        "trajectories.descriptions", path + ": $.trajectories.descriptions." + id +
                                         ": trajectory '" + id + "' is not in " +
                                         protocol.trajectories.features + " (" + IdsOf(set) + ")");
  }
  if (const auto unknown = FindUnknownTrajectory(protocol, set))  // the step kinds' fragments
    return base::Status::InvalidArgument(
        unknown->field, path + ": $." + unknown->field + ": trajectory '" + unknown->id +
                            "' is not in " + protocol.trajectories.features + " (" + IdsOf(set) +
                            ")");
  return base::Status::Ok();
}

// The set's videos that exist, probed and checked (media/clip_check.h): one line per problem.
std::vector<std::string> InspectVideos(const StudyFiles& files, const StudyFilesOptions& options) {
  const std::string& dir = files.protocol.trajectories.videos;
  std::vector<std::string> present;
  for (const std::string& id : files.set.ids())
    if (std::filesystem::is_regular_file(dir + "/" + id + ".mp4")) present.push_back(id + ".mp4");
  if (present.empty()) return {};
  auto inspection = media::InspectClips(dir, present, {.progress = options.media_progress});
  if (!inspection.ok()) return {"the videos were not inspected: " + inspection.status().message()};
  std::vector<media::ClipFinding> findings = media::CheckClips(inspection->clips);
  findings.insert(findings.end(), inspection->unreadable.begin(), inspection->unreadable.end());
  return media::DescribeFindings(dir, *inspection, findings);
}

std::string Fixed(double value, int digits) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.*f", digits, value);
  return text;
}

}  // namespace

base::StatusOr<learner::TrajectorySet> LoadTrajectories(const Protocol& protocol) {
  const TrajectorySource& source = protocol.trajectories;
  if (!std::filesystem::exists(source.features)) {
    std::string hint = "make the trajectory set first";
    if (!source.generate_environment.empty()) {
      const std::string folder = std::filesystem::path(source.features).parent_path().string();
      hint = "make it with: scalestudy envs generate " + source.generate_environment + " --n " +
             std::to_string(source.generate_size) + " --seed " +
             std::to_string(source.generate_seed) + " --out " + folder +
             " && scalestudy render --set " + folder;
    }
    return base::Status::Error("trajectories.features '" + source.features + "' does not exist; " +
                               hint);
  }
  auto set = learner::LoadTrajectorySetCsv(source.features);
  if (!set.ok()) return set.status();
  return learner::ScaleFeatures(*set, source.normalize);
}

base::StatusOr<StudyFiles> LoadStudyFiles(const std::string& path, StudyFilesOptions options) {
  auto protocol = LoadProtocol(path);
  if (!protocol.ok()) return protocol.status();
  auto set = LoadTrajectories(*protocol);
  if (!set.ok()) return base::Status::Error(path + ": " + set.status().message());
  if (base::Status s = CheckTrajectoryIds(*protocol, *set, path); !s.ok()) return s;
  if (auto learner = StudyLearner::Create(*protocol, *set); !learner.ok())
    return base::Status::Error(path + ": " + learner.status().message());

  StudyFiles files{std::move(protocol).value(), std::move(set).value(), {}, {}};
  files.missing_media = MissingMedia(files.set, files.protocol.trajectories.videos);
  if (!files.missing_media.empty() && options.require_media)
    return base::Status::Error(path + ": " + std::to_string(files.missing_media.size()) +
                               " videos or posters are missing, e.g. " +
                               files.missing_media.front() +
                               "; render them (scalestudy render --set DIR) or pass "
                               "--allow-missing-videos for a dry run with bots");
  files.warnings = files.protocol.warnings;
  if (options.inspect_media) {
    for (std::string& warning : InspectVideos(files, options)) {
      files.warnings.push_back(path + ": " + warning);
    }
  }
  if (files.protocol.trajectories.normalize == learner::FeatureScaling::kNone) {
    const std::vector<double> spreads = learner::FeatureSpreads(files.set);
    const double ratio = learner::FeatureSpreadRatio(files.set);
    if (ratio > kMaxFeatureSpreadRatio) {
      std::string listed;
      for (size_t j = 0; j < spreads.size(); ++j)
        listed += (j ? ", " : "") + files.set.feature_names()[j] + " " + Fixed(spreads[j], 3);
      files.warnings.push_back(
          path + ": $.trajectories: the features' spreads (standard deviations) differ by " +
          Fixed(ratio, 1) + "x (" + listed +
          "): with \"normalize\": \"none\" the learner's prior favours the widest features; "
          "set \"normalize\": \"zscore\" unless these units are what participants weigh "
          "(docs/operations.md, section 1)");
    }
  }
  return files;
}

}  // namespace scalestudy::study
