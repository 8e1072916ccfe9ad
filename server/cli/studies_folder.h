// The studies `scalestudy serve` serves, loaded into its catalog: the one protocol of --protocol,
// or every *.json protocol of `serve --studies DIR`, each under its own study id, all on one
// database. Reread (SIGHUP, or a superuser's dashboard action) applies what changed in DIR: a
// new file adds its study, a changed one is served in its new form when the store accepts it
// (else the running form stays, with the reason), a removed one closes its study (its data stay,
// its participants in progress may finish; it is no longer served after a restart).
#ifndef SERVER_CLI_STUDIES_FOLDER_H_
#define SERVER_CLI_STUDIES_FOLDER_H_

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "base/status.h"
#include "http/study_catalog.h"
#include "study/engine.h"

namespace scalestudy {

struct StudiesFolderOptions {
  std::string database, secret_key;
  bool allow_missing_videos = false;
  std::optional<std::uint64_t> seed = std::nullopt;           // serve --seed
  std::function<void(const std::string&)> log = nullptr;      // the server's failure log
  std::function<void(const std::string&)> warning = nullptr;  // a protocol's warnings, at load
  std::function<void(int, int)> media_progress = nullptr;     // videos probed at load
};

class StudiesFolder {
 public:
  explicit StudiesFolder(StudiesFolderOptions options) : options_(std::move(options)) {}

  // Serves the protocol `file` (serve --protocol); the message names the file on failure.
  base::Status LoadFile(const std::string& file);
  // Serves every *.json in `dir`, by name. A file that cannot be served (a broken protocol, a
  // changed one of a study with participants, a second file of one study id) is refused with the
  // reason and the others are served: {"added": [study ids], "refused": [{"file", "reason"}]}. An
  // error when `dir` is no folder, holds no protocol, or none of its protocols can be served.
  base::StatusOr<nlohmann::json> LoadFolder(const std::string& dir);
  // Applies what changed in the folder since: {"added", "reloaded", "closed", "unchanged":
  // [study ids], "refused": [{"file", "reason"}]}. Without a folder, kConflict.
  base::StatusOr<nlohmann::json> Reread();

  http::StudyCatalog& catalog() { return catalog_; }

 private:
  struct Loaded {
    std::string study_id, text;  // the protocol file's study and its text when loaded
  };
  // The study of `file` as an engine on the database, with its media folder.
  base::StatusOr<std::shared_ptr<http::ServedStudy>> Load(const std::string& file);
  std::vector<std::string> ProtocolFiles() const;
  // Reread's steps, under `mutex_`, each adding to `report`: closing the study `study_id` (still
  // served until the restart, for those in progress), and the one file `file`.
  void CloseStudy(const std::string& study_id, nlohmann::json& report);
  void RereadFile(const std::string& file, nlohmann::json& report);

  StudiesFolderOptions options_;
  http::StudyCatalog catalog_;
  std::string dir_;
  std::mutex mutex_;                     // one reread at a time
  std::map<std::string, Loaded> files_;  // by file path
};

}  // namespace scalestudy

#endif  // SERVER_CLI_STUDIES_FOLDER_H_
