// The store's aggregates over one connection, for code that writes several in one transaction
// (the engine's commit of an answer: the step type's rows, the next step, the progress).
#ifndef SERVER_STORE_STORES_H_
#define SERVER_STORE_STORES_H_

#include "store/admin_store.h"
#include "store/participant_store.h"
#include "store/posterior_store.h"

namespace scalestudy::store {

struct Stores {
  explicit Stores(Database& database)
      : db(database), participants(database), posteriors(database), admin(database) {}
  Database& db;                   // the connection: the step kinds' own tables (step_table.h)
  ParticipantStore participants;  // participants and steps
  PosteriorStore posteriors;      // the posterior snapshots
  AdminStore admin;               // the study row and access
};

}  // namespace scalestudy::store

#endif  // SERVER_STORE_STORES_H_
