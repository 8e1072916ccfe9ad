// Protocol versions (docs/operations.md, "Running a lab's server"): a study's protocol changed
// while it has participants becomes a new version instead of being refused. Every version keeps
// its text and SHA-256 (store/protocol_version_store.h); each participant is bound to the version
// they registered under and served by it to the end; new participants get the current one. A
// change that would break what is stored (a block removed or moved, its role or feedback type
// changed, a condition removed, another trajectory set) is refused with the reason.
#ifndef SERVER_STUDY_PROTOCOL_VERSIONS_H_
#define SERVER_STUDY_PROTOCOL_VERSIONS_H_

#include <optional>
#include <string>

#include "base/status.h"
#include "learner/trajectory_set.h"
#include "store/database.h"
#include "store/protocol_version_store.h"
#include "study/protocol.h"

namespace scalestudy::study {

// The fingerprint of a trajectory set as the learner sees it (after "normalize"): SHA-256 of its
// ids, feature names and features. Every version of a study must have the same one: stored
// answers name its trajectories, and posteriors are replayed from its features.
std::string TrajectorySetSha256(const learner::TrajectorySet& set);

// Why answers stored under `served` would no longer fit `changed`, or nullopt when they would.
// Blocks are stored by position, so `changed` keeps each of `served`'s blocks at its place, with
// its id, role, feedback kind and epsilon (it may add blocks after them); it keeps each of its
// conditions.
std::optional<std::string> BreakingChange(const Protocol& served, const Protocol& changed);

// Where two versions' learning or validation differ as written in their files (the "model"
// section and each block, by position), or nullopt when they are the same: the analysis pools
// such versions only when told to.
std::optional<std::string> LearningDifference(const Protocol& a, const Protocol& b);

// A stored version's protocol; relative paths are resolved against `source_dir` (every version
// of a study shares its files' folder).
base::StatusOr<Protocol> StoredVersionProtocol(const std::string& study_id,
                                               const store::ProtocolVersionRow& row,
                                               const std::string& source_dir);

// What starting a server with a protocol did to its study's versions.
enum class VersionChange {
  kSame,          // the current version's text
  kStored,        // the study's first protocol, or a change while no one has registered under
                  // the current version (which it replaces)
  kNewVersion,    // a change while participants exist: a new version
  kBackToEarlier  // the text of an earlier version, which is current again
};
struct SettledVersion {
  int version = 1;
  VersionChange change = VersionChange::kSame;
};

// Makes `protocol` (with the trajectory set of fingerprint `set_sha256`) the current version of
// its study, in one transaction: stores the study if it is new. An error (Status::Error) says why
// for a change that would break the stored data.
base::StatusOr<SettledVersion> SettleProtocolVersion(store::Database& db, const Protocol& protocol,
                                                     const std::string& set_sha256);

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_PROTOCOL_VERSIONS_H_
