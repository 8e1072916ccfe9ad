#include "cli/studies_folder.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "study/protocol.h"
#include "study/study_files.h"

namespace scalestudy {
namespace {

using nlohmann::json;

std::string ReadText(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The study id a protocol file names, read before its study is loaded: loading stores the
// protocol, which must not happen for a file that takes another file's study.
base::StatusOr<std::string> StudyIdOf(const std::string& file) {
  auto protocol = study::LoadProtocol(file);
  if (!protocol.ok()) return protocol.status();
  return protocol->study_id;
}

}  // namespace

base::StatusOr<std::shared_ptr<http::ServedStudy>> StudiesFolder::Load(const std::string& file) {
  auto loaded = study::LoadStudyFiles(file, {.require_media = !options_.allow_missing_videos,
                                             .media_progress = options_.media_progress});
  if (!loaded.ok()) return loaded.status();
  if (options_.warning)
    for (const std::string& warning : loaded->warnings) options_.warning(warning);
  const std::string videos = loaded->protocol.trajectories.videos;
  const size_t missing_media = loaded->missing_media.size();
  auto engine = study::StudyEngine::Create(std::move(loaded->protocol), std::move(loaded->set),
                                           {.database = options_.database,
                                            .secret_key = options_.secret_key,
                                            .database_connections = 8,
                                            .log = options_.log,
                                            .seed = options_.seed});
  if (!engine.ok())
    return base::Status::Error(file + ": " + options_.database + ": " + engine.status().message());
  auto served = std::make_shared<http::ServedStudy>(
      std::shared_ptr<study::StudyEngine>(std::move(*engine)), videos, file);
  served->missing_media = missing_media;
  return served;
}

base::Status StudiesFolder::LoadFile(const std::string& file) {
  auto study = Load(file);
  if (!study.ok()) return study.status();
  files_[file] = {(*study)->id(), ReadText(file)};
  catalog_.Put(std::move(*study));
  return base::Status::Ok();
}

std::vector<std::string> StudiesFolder::ProtocolFiles() const {
  std::vector<std::string> files;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(dir_, error))
    if (entry.is_regular_file() && entry.path().extension() == ".json")
      files.push_back(entry.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

base::StatusOr<json> StudiesFolder::LoadFolder(const std::string& dir) {
  std::lock_guard lock(mutex_);
  if (!std::filesystem::is_directory(dir))
    return base::Status::InvalidArgument("--studies", "--studies " + dir + ": not a folder");
  dir_ = dir;
  const std::vector<std::string> files = ProtocolFiles();
  if (files.empty())
    return base::Status::InvalidArgument("--studies",
                                         "--studies " + dir + ": no protocol (*.json) in it");
  json report = {{"added", json::array()}, {"refused", json::array()}};
  std::map<std::string, std::string> file_of_study;
  for (const std::string& file : files) {
    auto refuse = [&](const std::string& reason) {
      report["refused"].push_back({{"file", file}, {"reason", reason}});
    };
    auto id = StudyIdOf(file);
    if (!id.ok()) {
      refuse(id.status().message());
      continue;
    }
    if (const auto other = file_of_study.find(*id); other != file_of_study.end()) {
      refuse(file + ": study id '" + *id + "' is also the study of " + other->second +
             "; every protocol in the folder needs its own study.id");
      continue;
    }
    auto study = Load(file);
    if (!study.ok()) {
      refuse(study.status().message());
      continue;
    }
    file_of_study[*id] = file;
    files_[file] = {*id, ReadText(file)};
    catalog_.Put(std::move(*study));
    report["added"].push_back(*id);
  }
  if (report["added"].empty()) {
    std::string reasons;
    for (const json& refused : report["refused"])
      reasons += "\n  " + refused["reason"].get<std::string>();
    return base::Status::InvalidArgument(
        "--studies", "--studies " + dir + ": no study can be served:" + reasons);
  }
  return report;
}

namespace {

void Refuse(json& report, const std::string& file, const std::string& reason) {
  report["refused"].push_back({{"file", file}, {"reason", reason}});
}

}  // namespace

void StudiesFolder::CloseStudy(const std::string& study_id, json& report) {
  const auto study = catalog_.Find(study_id);
  if (!study) return;
  if (base::Status closed = study->engine->SetStudyOpen(false); !closed.ok())
    return Refuse(report, study->source,
                  "could not close study '" + study_id + "': " + closed.message());
  report["closed"].push_back(study_id);
}

void StudiesFolder::RereadFile(const std::string& file, json& report) {
  const std::string text = ReadText(file);
  const auto known = files_.find(file);
  if (known != files_.end() && known->second.text == text) {
    report["unchanged"].push_back(known->second.study_id);
    return;
  }
  const std::string kept = known != files_.end() ? " (study '" + known->second.study_id +
                                                       "' keeps being served as it was)"
                                                 : "";
  auto named = StudyIdOf(file);
  if (!named.ok()) return Refuse(report, file, named.status().message() + kept);
  const std::string id = *named;
  const auto existing = catalog_.Find(id);
  const bool same_file = known != files_.end() && known->second.study_id == id;
  if (existing && !same_file && existing->source != file)
    return Refuse(report, file,
                  "study id '" + id + "' is already the study of " + existing->source);
  auto study = Load(file);
  if (!study.ok()) return Refuse(report, file, study.status().message() + kept);
  if (known != files_.end() && known->second.study_id != id)
    CloseStudy(known->second.study_id, report);
  report[same_file ? "reloaded" : "added"].push_back(id);
  files_[file] = {id, text};
  catalog_.Put(std::move(*study));
}

base::StatusOr<json> StudiesFolder::Reread() {
  std::lock_guard lock(mutex_);
  if (dir_.empty())
    return base::Status::Conflict(
        "", "this server serves one protocol file (--protocol), not a studies folder");
  json report = {{"added", json::array()},
                 {"reloaded", json::array()},
                 {"closed", json::array()},
                 {"unchanged", json::array()},
                 {"refused", json::array()}};
  const std::vector<std::string> files = ProtocolFiles();
  const std::set<std::string> present(files.begin(), files.end());
  // Removed files: their studies close.
  for (auto it = files_.begin(); it != files_.end();) {
    if (present.count(it->first)) {
      ++it;
      continue;
    }
    CloseStudy(it->second.study_id, report);
    it = files_.erase(it);
  }
  for (const std::string& file : files) RereadFile(file, report);
  return report;
}

}  // namespace scalestudy
