// The studies one server serves, by study id (serve --protocol: one; serve --studies DIR: every
// protocol in DIR): each one's engine, dashboard and media folder. Entries are added, replaced
// and removed while requests run; a request holds the entry it found to its end. Thread-safe.
#ifndef SERVER_HTTP_STUDY_CATALOG_H_
#define SERVER_HTTP_STUDY_CATALOG_H_

#include <functional>
#include <map>
#include <memory>
#include <shared_mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "admin/dashboard.h"
#include "base/status.h"
#include "study/engine.h"

namespace scalestudy::http {

struct ServedStudy {
  ServedStudy(std::shared_ptr<study::StudyEngine> served, std::string videos,
              std::string protocol_file = "")
      : engine(std::move(served)),
        dashboard(engine->context(),
                  [engine = engine.get()](int version) { return engine->VersionContext(version); }),
        videos_dir(std::move(videos)),
        source(std::move(protocol_file)) {}
  const std::string& id() const { return engine->protocol().study_id; }

  std::shared_ptr<study::StudyEngine> engine;
  admin::Dashboard dashboard;  // of the engine's study
  std::string videos_dir;      // its trajectory set's <id>.mp4 and <id>.jpg
  std::string source;          // the protocol file it was read from ("" when not from a file)
  size_t missing_media = 0;    // videos and posters not found when it was loaded
};

class StudyCatalog {
 public:
  // Serves `study`, instead of the study with its id if there is one.
  void Put(std::shared_ptr<ServedStudy> study);
  // Stops serving `study_id` (its requests in flight finish). Whether it was served.
  bool Remove(std::string_view study_id);

  // The study `study_id`, or null.
  std::shared_ptr<ServedStudy> Find(std::string_view study_id) const;
  // Every study, by id.
  std::vector<std::shared_ptr<ServedStudy>> All() const;
  size_t size() const;

  // The study whose participant has the link `token`. With one study, that study (its engine
  // answers an unknown link itself); with several, each engine is asked once and the answer
  // remembered. Null when no study knows the token; kUnavailable when a database could not say.
  base::StatusOr<std::shared_ptr<ServedStudy>> ForToken(std::string_view token);

 private:
  static constexpr size_t kMaxRememberedTokens = 200'000;

  mutable std::shared_mutex mutex_;
  std::map<std::string, std::shared_ptr<ServedStudy>, std::less<>> studies_;
  std::unordered_map<std::string, std::string> token_study_;  // link token -> study id
};

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_STUDY_CATALOG_H_
