// The files a protocol names (its trajectory set and media), loaded and checked as `serve` checks
// them before it serves: `check-protocol` runs the same checks, so its "ok" means "will serve".
// Every error names the protocol file and, where one is at fault, the JSON path.
#ifndef SERVER_STUDY_STUDY_FILES_H_
#define SERVER_STUDY_STUDY_FILES_H_

#include <functional>
#include <string>
#include <vector>

#include "base/status.h"
#include "learner/trajectory_set.h"
#include "study/protocol.h"

namespace scalestudy::study {

// The protocol's trajectory set as every part of the server uses it: the features CSV, rescaled
// as its "normalize" says. A missing CSV is an error that says how to make it.
base::StatusOr<learner::TrajectorySet> LoadTrajectories(const Protocol& protocol);

struct StudyFilesOptions {
  bool require_media = true;  // missing videos or posters are an error (else only counted)
  // Probe every video (media/clip_check.h: codec, pixel format, index first, bitrate, equal
  // lengths and sizes); what is not web-ready becomes warnings naming each file and the fix.
  bool inspect_media = true;
  // Called as clips are probed (the first inspection of a set takes seconds; later ones read
  // the folder's cache). Null: silent.
  std::function<void(int done, int total)> media_progress = nullptr;
};

struct StudyFiles {
  Protocol protocol;
  learner::TrajectorySet set;              // as LoadTrajectories gives it
  std::vector<std::string> missing_media;  // videos and posters not found
  // The protocol's warnings, then those about the files: features whose spreads differ by more
  // than 10x while "normalize" is "none", and clips that are not web-ready.
  std::vector<std::string> warnings;
};

// The largest ratio of feature spreads (learner::FeatureSpreadRatio) that raw features may have
// without a warning.
inline constexpr double kMaxFeatureSpreadRatio = 10.0;

// Loads the protocol at `path` and its files; checks that the set has every trajectory the
// protocol names (attention checks), that the learner accepts the protocol with this set
// (StudyLearner::Create) and, unless options say otherwise, that every video and poster exists
// and how web-ready the videos are.
base::StatusOr<StudyFiles> LoadStudyFiles(const std::string& path, StudyFilesOptions options = {});

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_STUDY_FILES_H_
