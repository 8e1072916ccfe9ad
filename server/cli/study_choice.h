// Which study of a database a command works on: the one asked for (--study ID), or the
// database's only one. The error says which studies the database holds.
#ifndef SERVER_CLI_STUDY_CHOICE_H_
#define SERVER_CLI_STUDY_CHOICE_H_

#include <algorithm>
#include <string>

#include "base/status.h"
#include "store/database.h"
#include "store/study_export.h"

namespace scalestudy {

// kInvalidArgument (field "study") when `requested` is empty and the database holds several.
inline base::StatusOr<std::string> ChooseStudy(store::Database& db, const std::string& requested) {
  auto ids = store::StudyIds(db);
  if (!ids.ok()) return base::Status::Error(db.name() + ": " + ids.status().message());
  std::string listed;
  for (const std::string& id : *ids) listed += (listed.empty() ? "" : ", ") + id;
  if (!requested.empty()) {
    if (std::find(ids->begin(), ids->end(), requested) != ids->end()) return requested;
    return base::Status::Error(db.name() + " has no study '" + requested + "'" +
                               (ids->empty() ? " (it holds none)" : "; it holds: " + listed));
  }
  if (ids->empty()) return base::Status::Error(db.name() + " holds no study yet");
  if (ids->size() > 1)
    return base::Status::InvalidArgument("study", db.name() + " holds " +
                                                      std::to_string(ids->size()) + " studies (" +
                                                      listed + "): choose one with --study ID");
  return ids->front();
}

}  // namespace scalestudy

#endif  // SERVER_CLI_STUDY_CHOICE_H_
