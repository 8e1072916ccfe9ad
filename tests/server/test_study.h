// What tests of the study need without HTTP: the shipped protocols, their trajectory sets
// (generated once per build), temporary folders.
#ifndef TESTS_SERVER_TEST_STUDY_H_
#define TESTS_SERVER_TEST_STUDY_H_

#include <unistd.h>

#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "environments/driver_set.h"
#include "environments/fetch.h"
#include "environments/set_files.h"
#include "learner/feature_scaling.h"
#include "learner/trajectory_set.h"
#include "study/protocol.h"

namespace scalestudy::testing {

// The shipped protocol `name` (study_protocols/<name>.json).
inline study::Protocol ShippedProtocol(const std::string& name) {
  return study::LoadProtocol(std::string(SCALESTUDY_SOURCE_DIR) + "/study_protocols/" + name +
                             ".json")
      .value();
}

// How many times `what` occurs in `text` (overlaps counted).
inline size_t CountOccurrences(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// A cheaper posterior sampler, for tests of what the server stores, serves, exports and analyses
// rather than of how well it learns: 50 samples after 200 burn-in steps, thinned by 5, and 5
// resample-move sweeps after each answer (the shipped protocols keep 200 after 1000, by 50, with
// 15 sweeps). Under the sanitizers the sampler and information gain over its samples are most of
// such a test's time.
inline study::Protocol WithLightSampler(study::Protocol protocol) {
  protocol.model.sampler.num_samples = 50;
  protocol.model.sampler.burn_in = 200;
  protocol.model.sampler.thinning = 5;
  protocol.model.sampler.move_sweeps = 5;
  return protocol;
}
// The same in a protocol's JSON text, before it is parsed or written for a server process.
inline void UseLightSampler(nlohmann::json& protocol) {
  const learner::SamplerOptions light = WithLightSampler(study::Protocol{}).model.sampler;
  protocol["model"]["samples"] = light.num_samples;
  protocol["model"]["burn_in"] = light.burn_in;
  protocol["model"]["thinning"] = light.thinning;
  protocol["model"]["move_sweeps"] = light.move_sweeps;
}

// The protocol's trajectory set as its "generate" section says, generated once per build: ctest
// runs every test in a process of its own, and generating the driver set takes a second (several
// under the sanitizers), so the first process writes it to SCALESTUDY_TEST_SET_CACHE (full
// precision, read back bit for bit) and the others read it. Rebuilding the environments library
// empties that folder (tests/CMakeLists.txt), so a changed generator is never read stale.
inline learner::TrajectorySet GenerateSetFor(const study::Protocol& protocol) {
  const auto& source = protocol.trajectories;
  if (source.generate_environment == "driver") {
    environments::DriverSetOptions options;
    options.size = source.generate_size;
    options.seed = source.generate_seed;
    return environments::GenerateDriverSet(options).value().features;
  }
  return environments::GenerateFetchSet(source.generate_size, source.generate_seed)
      .value()
      .features;
}

// The protocol's trajectory set as generated, before its "normalize" (what a features CSV of the
// study holds).
inline const learner::TrajectorySet& RawSetFor(const study::Protocol& protocol) {
  static std::map<std::string, learner::TrajectorySet> cache;
  static std::mutex mutex;
  std::lock_guard lock(mutex);
  const auto& source = protocol.trajectories;
  const std::string key = source.generate_environment + "_" + std::to_string(source.generate_size) +
                          "_" + std::to_string(source.generate_seed);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
#ifdef SCALESTUDY_TEST_SET_CACHE
  const std::filesystem::path folder = SCALESTUDY_TEST_SET_CACHE;
  const std::string file = (folder / (key + ".csv")).string();
  if (auto stored = learner::LoadTrajectorySetCsv(file); stored.ok())
    return cache.emplace(key, std::move(stored).value()).first->second;
  learner::TrajectorySet set = GenerateSetFor(protocol);
  std::error_code ignored;
  std::filesystem::create_directories(folder, ignored);
  // Written aside and renamed: a process reading it concurrently sees all of it or none.
  const std::string partial = file + "." + std::to_string(::getpid());
  if (environments::WriteFeaturesCsv(set, partial).ok())
    std::filesystem::rename(partial, file, ignored);
  return cache.emplace(key, std::move(set)).first->second;
#else
  return cache.emplace(key, GenerateSetFor(protocol)).first->second;
#endif
}

// The set as the server's learner sees it: RawSetFor with the protocol's "normalize" applied
// (study::LoadTrajectories does the same to the features CSV).
inline const learner::TrajectorySet& SetFor(const study::Protocol& protocol) {
  const learner::TrajectorySet& raw = RawSetFor(protocol);
  if (protocol.trajectories.normalize == learner::FeatureScaling::kNone) return raw;
  static std::map<std::pair<const learner::TrajectorySet*, learner::FeatureScaling>,
                  learner::TrajectorySet>
      cache;
  static std::mutex mutex;
  std::lock_guard lock(mutex);
  const auto key = std::make_pair(&raw, protocol.trajectories.normalize);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  return cache.emplace(key, learner::ScaleFeatures(raw, protocol.trajectories.normalize))
      .first->second;
}

inline std::string TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("scalestudy_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

}  // namespace scalestudy::testing

#endif  // TESTS_SERVER_TEST_STUDY_H_
