#pragma once
// The real-time control server's protocol (docs/server.md), without the sockets: one JSON request
// in, one JSON reply out. A Session holds the loaded scene's controller (engine/control/
// controller.hpp): a robot's program sets a target, then sends its measured sensor lengths once a
// period and receives the actuation command. Every request gets a reply; a bad one gets an error
// reply with a code and a message, and the session carries on.
//
// Request:  {"v": 1, "type": TYPE, ...fields}
// Reply:    {"v": 1, "ok": true, "type": TYPE, ...}  or  {"v": 1, "ok": false, "error": {"code", "message"}}
#include <memory>
#include <string>

namespace tendril {

constexpr int kProtocolVersion = 1;

class Session {
 public:
  /// With a scene loaded at start (the path `tendril serve` was given), or none ("" : load first).
  explicit Session(const std::string& scene_path = "", std::size_t max_message = 1 << 20);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  /// One request's text to its reply's text. Never throws.
  std::string handle(const std::string& request);
  /// The error reply for a request refused before it could be read (a multipart message).
  std::string reject(const std::string& code, const std::string& message);
  /// Whether a shutdown request was answered.
  bool shutdown_requested() const { return shutdown_; }
  long requests() const { return requests_; }
  long errors() const { return errors_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  bool shutdown_ = false;
  long requests_ = 0, errors_ = 0;
  std::size_t max_message_;
};

}  // namespace tendril
