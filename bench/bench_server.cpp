// Round-trip latency of `tendril serve` on the loopback (docs/server.md): median and 99th
// percentile, wall clock, for (1) a bare ZeroMQ REQ/REP echo of the same request text (the
// baseline, measured in the same run), (2) a get_state exchange (the protocol, JSON and the
// session without any solve), (3) a measure exchange on the Finger (one controller period: the
// estimator's forward kinematics, J_sa, the allocation QP) and (4) a set_target exchange (the
// inverse model), each from a REQ client in this process to a server thread.
//   bench_server --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <zmq.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "engine/server/serve.hpp"
#include "solvers/cholesky.hpp"

using namespace tendril;
using Clock = std::chrono::steady_clock;

namespace {

const std::string kScene = std::string(TENDRIL_SOURCE_DIR) + "/scenes/finger/control.yaml";

// A server thread (Tendril's or a bare echo) bound to a free loopback port.
class ServerThread {
 public:
  explicit ServerThread(bool echo) {
    thread_ = std::thread([this, echo] {
      if (echo) {
        zmq::context_t ctx(1);
        zmq::socket_t s(ctx, zmq::socket_type::rep);
        s.set(zmq::sockopt::linger, 0);
        s.bind("tcp://127.0.0.1:*");
        ready(s.get(zmq::sockopt::last_endpoint));
        while (!stop_) {
          zmq::pollitem_t item{static_cast<void*>(s), 0, ZMQ_POLLIN, 0};
          zmq::poll(&item, 1, std::chrono::milliseconds(50));
          if (!(item.revents & ZMQ_POLLIN)) continue;
          zmq::message_t m;
          if (s.recv(m)) s.send(m, zmq::send_flags::none);
        }
      } else {
        ServeOptions o;
        o.bind = "tcp://127.0.0.1:*";
        o.on_ready = [this](const std::string& e) { ready(e); };
        serve(kScene, o, stop_);
      }
    });
    std::unique_lock<std::mutex> l(m_);
    cv_.wait(l, [this] { return !endpoint_.empty(); });
  }
  ~ServerThread() {
    stop_ = true;
    thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }

 private:
  void ready(const std::string& e) {
    std::lock_guard<std::mutex> l(m_);
    endpoint_ = e;
    cv_.notify_all();
  }
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::mutex m_;
  std::condition_variable cv_;
  std::string endpoint_;
};

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(p * double(v.size())))];
}

// n round trips of `request` (alternating with `other` when given), microseconds each
std::vector<double> round_trips(zmq::socket_t& s, const std::string& request, const std::string& other, int n) {
  std::vector<double> us;
  for (int k = 0; k < n; ++k) {
    const std::string& text = other.empty() || k % 2 == 0 ? request : other;
    const auto t0 = Clock::now();
    s.send(zmq::buffer(text), zmq::send_flags::none);
    zmq::message_t reply;
    if (!s.recv(reply)) throw std::runtime_error("no reply");
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  return us;
}

void report(benchmark::State& bs, const std::vector<double>& us) {
  bs.counters["median_us"] = percentile(us, 0.5);
  bs.counters["p99_us"] = percentile(us, 0.99);
  bs.counters["exchanges"] = double(us.size());
}

void BM_Exchange(benchmark::State& bs, std::string kind) {
  const bool echo = kind == "echo";
  ServerThread server(echo);
  zmq::context_t ctx(1);
  zmq::socket_t s(ctx, zmq::socket_type::req);
  s.set(zmq::sockopt::rcvtimeo, 20000);
  s.set(zmq::sockopt::linger, 0);
  s.connect(server.endpoint());
  const std::string target = R"({"v": 1, "type": "set_target", "target": [-100.5836, -12.3664, 7.7101]})";
  const std::string target2 = R"({"v": 1, "type": "set_target", "target": [-100.9, -10.3, 7.6]})";
  const std::string state = R"({"v": 1, "type": "get_state"})";
  const std::string m1 = R"({"v": 1, "type": "measure", "lengths": [76.40]})";
  const std::string m2 = R"({"v": 1, "type": "measure", "lengths": [76.45]})";
  if (!echo) round_trips(s, target, "", 1);
  std::vector<double> us;
  for (auto _ : bs) {
    if (kind == "echo")
      us = round_trips(s, state, "", 5000);
    else if (kind == "get_state")
      us = round_trips(s, state, "", 5000);
    else if (kind == "measure")
      us = round_trips(s, m1, m2, 400);
    else
      us = round_trips(s, target2, target, 200);
  }
  report(bs, us);
  bs.SetLabel(echo ? "bare ZeroMQ REQ/REP echo of a get_state request (baseline)" : kind + " exchange with tendril serve (Finger)");
}

}  // namespace

int main(int argc, char** argv) {
  solvers::set_blas_threads(1);
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  for (const char* kind : {"echo", "get_state", "measure", "set_target"})
    benchmark::RegisterBenchmark((std::string("server/") + kind).c_str(), BM_Exchange, std::string(kind))
        ->Iterations(1)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  benchmark::AddCustomContext("baseline", "a bare ZeroMQ echo on the same loopback, same run");
  benchmark::AddCustomContext("clock", "wall clock per exchange (steady_clock), client and server threads in one process");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
