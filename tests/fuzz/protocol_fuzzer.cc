// libFuzzer target: the study protocol parser on arbitrary text. It must return a protocol or an
// error naming the JSON path, never crash, hang or read out of bounds.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "study/protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto protocol = scalestudy::study::ParseProtocol(text, "fuzz.json", "/nonexistent");
  if (!protocol.ok() && protocol.status().message().empty()) __builtin_trap();  // errors explain
  return 0;
}
