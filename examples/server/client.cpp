// A robot program's side of `tendril serve` (docs/server.md), in C++ with cppzmq and
// nlohmann-json: greet the server, set a target, then once a period send the measured sensor
// lengths and apply the command it returns. The "robot" here is a stand-in: its sensors read the
// desired lengths plus an offset that decays as the commands come in.
//   tendril_server_client ADDRESS [PERIODS]
#include <nlohmann/json.hpp>
#include <zmq.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

using json = nlohmann::json;

namespace {

json ask(zmq::socket_t& s, const json& request) {
  const std::string text = request.dump();
  s.send(zmq::buffer(text), zmq::send_flags::none);
  zmq::message_t reply;
  if (!s.recv(reply)) throw std::runtime_error("no reply within the timeout");
  return json::parse(reply.to_string());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s ADDRESS [PERIODS]\n", argv[0]);
    return 2;
  }
  const int periods = argc > 2 ? std::atoi(argv[2]) : 10;
  try {
    zmq::context_t context(1);
    zmq::socket_t socket(context, zmq::socket_type::req);
    socket.set(zmq::sockopt::rcvtimeo, 10000);
    socket.set(zmq::sockopt::linger, 0);
    socket.connect(argv[1]);
    const json hello = ask(socket, {{"v", 1}, {"type", "hello"}});
    if (!hello["ok"].get<bool>()) throw std::runtime_error(hello.dump());
    std::printf("server %s, scene %s, %zu sensor(s), %zu actuator(s)\n", hello["server"].get<std::string>().c_str(),
                hello["scene"].get<std::string>().c_str(), hello["sensors"].size(), hello["actuators"].size());
    const json target = ask(socket, {{"v", 1}, {"type", "set_target"}, {"target", {-100.5836, -12.3664, 7.7101}}});
    if (!target["ok"].get<bool>()) throw std::runtime_error(target.dump());
    std::vector<double> desired = target["desired"].get<std::vector<double>>();
    for (int k = 0; k < periods; ++k) {
      std::vector<double> lengths = desired;
      for (double& l : lengths) l += 0.5 * std::pow(0.7, k);  // the stand-in robot
      const json m = ask(socket, {{"v", 1}, {"type", "measure"}, {"lengths", lengths}});
      if (!m["ok"].get<bool>()) throw std::runtime_error(m.dump());
      std::printf("period %d: command", m["period"].get<int>());
      for (double u : m["command"].get<std::vector<double>>()) std::printf(" %.6g", u);
      std::printf("\n");
    }
    const json state = ask(socket, {{"v", 1}, {"type", "get_state"}});
    std::printf("state: %d periods served\n", state["periods"].get<int>());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "client: %s\n", e.what());
    return 1;
  }
}
