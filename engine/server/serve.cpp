#include "engine/server/serve.hpp"

#include <zmq.hpp>

#include <string>

#include "engine/error.hpp"
#include "engine/server/session.hpp"

namespace tendril {

ServeOutcome serve(const std::string& scene_path, const ServeOptions& options, const std::atomic<bool>& stop) {
  Session session(scene_path, options.max_message);
  zmq::context_t context(1);
  zmq::socket_t socket(context, zmq::socket_type::rep);
  socket.set(zmq::sockopt::linger, 500);  // ms: the last reply (shutdown's) is delivered before the socket closes
  // a hard cap far above the soft limit: ZeroMQ drops larger messages (and the peer) unread; the
  // session answers anything between the two with a too_large error
  socket.set(zmq::sockopt::maxmsgsize, int64_t(16 * options.max_message + 4096));
  try {
    socket.bind(options.bind);
  } catch (const zmq::error_t& e) {
    throw InputError("--bind " + options.bind.substr(0, 200) + ": cannot bind (" + e.what() + ")" +
                     (e.num() == EADDRINUSE ? ": the address is in use" : ""));
  }
  if (options.on_ready) options.on_ready(socket.get(zmq::sockopt::last_endpoint));
  ServeOutcome out;
  while (!stop.load()) {
    zmq::pollitem_t item{static_cast<void*>(socket), 0, ZMQ_POLLIN, 0};
    try {
      zmq::poll(&item, 1, std::chrono::milliseconds(100));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;  // a signal: the loop checks the stop flag
      throw;
    }
    if (!(item.revents & ZMQ_POLLIN)) continue;
    zmq::message_t request;
    if (!socket.recv(request, zmq::recv_flags::dontwait)) continue;
    // a multipart request: the rest is read and the whole answered as one (malformed) request
    const std::string text = request.to_string();
    const bool multipart = request.more();
    for (bool more = multipart; more;) {
      zmq::message_t part;
      if (!socket.recv(part)) break;
      more = part.more();
    }
    const std::string reply = multipart ? session.reject("bad_message", "a request is one message, not a multipart one")
                                        : session.handle(text);
    socket.send(zmq::buffer(reply), zmq::send_flags::none);
    if (session.shutdown_requested()) {
      out.by_request = true;
      break;
    }
  }
  out.requests = session.requests();
  out.errors = session.errors();
  return out;
}

}  // namespace tendril
