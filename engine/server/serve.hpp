#pragma once
// `tendril serve`: a ZeroMQ REP socket bound to an address, answering each request through a
// Session (session.hpp). One request at a time, so clients take turns; a client that disappears
// leaves nothing waiting (its reply is dropped). Stops on a `shutdown` request or when `stop`
// becomes true (the CLI sets it from SIGINT/SIGTERM), within 100 ms.
#include <atomic>
#include <cstddef>
#include <functional>
#include <string>

namespace tendril {

struct ServeOptions {
  std::string bind = "tcp://127.0.0.1:5555";
  std::size_t max_message = 1 << 20;  ///< bytes; longer requests get a too_large error reply
  /// called once the socket is bound (e.g. to print the address)
  std::function<void(const std::string&)> on_ready;
};

struct ServeOutcome {
  long requests = 0, errors = 0;
  bool by_request = false;  ///< a shutdown request ended it (else the stop flag)
};

/// Serves until shutdown; InputError when the address is malformed or in use, or the scene is bad.
ServeOutcome serve(const std::string& scene_path, const ServeOptions& options, const std::atomic<bool>& stop);

}  // namespace tendril
