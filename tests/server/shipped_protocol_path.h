// The path of a shipped protocol file, study_protocols/<file>, for tests.
#ifndef TESTS_SERVER_SHIPPED_PROTOCOL_PATH_H_
#define TESTS_SERVER_SHIPPED_PROTOCOL_PATH_H_

#include <string>

namespace scalestudy::testing {

inline std::string ShippedProtocolPath(const std::string& file) {
  return std::string(SCALESTUDY_SOURCE_DIR) + "/study_protocols/" + file;
}

}  // namespace scalestudy::testing

#endif  // TESTS_SERVER_SHIPPED_PROTOCOL_PATH_H_
