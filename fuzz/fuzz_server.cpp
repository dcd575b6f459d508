// libFuzzer target: the control server's protocol (engine/server/session.hpp). Each input is a
// sequence of requests, one per line, handled in turn by one Session on the Finger control
// scenario (so a fuzzed set_target can be followed by fuzzed measures). Session::handle must
// answer everything with a JSON reply and never throw; a crash, a hang, an escaping exception, a
// reply that is not JSON or a sanitizer report is a finding.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "engine/server/session.hpp"

namespace {
std::unique_ptr<tendril::Session> g_session;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  g_session = std::make_unique<tendril::Session>(std::string(TENDRIL_SOURCE_DIR) + "/scenes/finger/control.yaml", 1 << 16);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // a fresh session now and then, so that no input depends on a long history
  static int runs = 0;
  if (++runs % 64 == 0)
    g_session = std::make_unique<tendril::Session>(std::string(TENDRIL_SOURCE_DIR) + "/scenes/finger/control.yaml", 1 << 16);
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  std::size_t start = 0;
  for (int k = 0; k < 16 && start <= all.size(); ++k) {
    const std::size_t end = std::min(all.find('\n', start), all.size());
    const std::string reply = g_session->handle(std::string(all.substr(start, end - start)));
    const auto j = nlohmann::json::parse(reply, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("ok")) {
      std::fprintf(stderr, "fuzz_server: a reply that is not a protocol reply: %s\n", reply.substr(0, 200).c_str());
      std::abort();
    }
    if (end == all.size()) break;
    start = end + 1;
  }
  return 0;
}
