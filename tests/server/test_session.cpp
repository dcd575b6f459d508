// The control server's protocol (engine/server/session.hpp) without sockets: a round trip of
// every request type on the Finger scenario, then a batch of malformed, oversized, out-of-order and
// unknown requests, each answered with its error code, after which the session still answers
// correctly. The commands are checked against the controller driven directly.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "engine/control/control_loop.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/server/session.hpp"
#include "support/test_support.hpp"

using namespace tendril;
using json = nlohmann::json;

namespace {

const std::string kScene = test::source_path("scenes/finger/control.yaml");
const std::array<double, 3> kTarget{-100.5836, -12.3664, 7.7101};

json ask(Session& s, const json& request) { return json::parse(s.handle(request.dump())); }
json ask_text(Session& s, const std::string& text) { return json::parse(s.handle(text)); }

}  // namespace

TEST(ServerSession, EveryRequestTypeRoundTrips) {
  Session s(kScene);
  const json hello = ask(s, {{"v", 1}, {"type", "hello"}});
  ASSERT_TRUE(hello["ok"]) << hello;
  EXPECT_EQ(hello["protocol"], kProtocolVersion);
  EXPECT_EQ(hello["sensors"], json::array({"top"}));
  EXPECT_EQ(hello["actuators"], json::array({"cable"}));
  const json load = ask(s, {{"v", 1}, {"type", "load"}, {"scene", kScene}});
  ASSERT_TRUE(load["ok"]) << load;
  const json target = ask(s, {{"v", 1}, {"type", "set_target"}, {"target", kTarget}});
  ASSERT_TRUE(target["ok"]) << target;
  // the same controller driven directly gives the same commands, to the last bit
  const SceneDef scene = load_scene(kScene);
  const ControlModels cm = control_models(scene);
  SensorSpaceController direct(cm.model, cm.estimator, cm.settings);
  direct.set_reference(direct.reference(kTarget));
  EXPECT_EQ(target["feedforward"][0].get<double>(), direct.command()[0]);
  const double desired = target["desired"][0].get<double>();
  for (int k = 0; k < 5; ++k) {
    const double measured = desired + 0.4 * (k + 1);
    const json m = ask(s, {{"v", 1}, {"type", "measure"}, {"lengths", {measured}}});
    ASSERT_TRUE(m["ok"]) << m;
    const auto step = direct.step({measured});
    EXPECT_EQ(m["command"][0].get<double>(), step.command[0]) << "period " << k;
    EXPECT_EQ(m["period"], k + 1);
    EXPECT_TRUE(m["estimator_converged"]);
  }
  const json state = ask(s, {{"v", 1}, {"type", "get_state"}});
  ASSERT_TRUE(state["ok"]) << state;
  EXPECT_EQ(state["periods"], 5);
  EXPECT_EQ(state["command"][0].get<double>(), direct.command()[0]);
  EXPECT_EQ(state["integral"][0].get<double>(), direct.integral()[0]);
  const json gains = ask(s, {{"v", 1}, {"type", "set_gains"}, {"kp", 0.2}, {"ki", 0.001}});
  ASSERT_TRUE(gains["ok"]) << gains;
  EXPECT_EQ(ask(s, {{"v", 1}, {"type", "hello"}})["kp"], 0.2);
  // new gains keep the command and the target; the integral restarts
  const json after = ask(s, {{"v", 1}, {"type", "get_state"}});
  EXPECT_EQ(after["command"][0].get<double>(), direct.command()[0]);
  EXPECT_EQ(after["integral"][0].get<double>(), 0.0);
  EXPECT_TRUE(after["has_target"]);
  EXPECT_EQ(s.reject("bad_message", "multipart"), R"({"error":{"code":"bad_message","message":"multipart"},"ok":false,"v":1})");
  const json bye = ask(s, {{"v", 1}, {"type", "shutdown"}});
  EXPECT_TRUE(bye["ok"]);
  EXPECT_TRUE(s.shutdown_requested());
}

TEST(ServerSession, MalformedRequestsGetErrorRepliesAndTheSessionGoesOn) {
  Session fresh("", 4096);
  EXPECT_EQ(ask(fresh, {{"v", 1}, {"type", "measure"}, {"lengths", {1.0}}})["error"]["code"], "out_of_order");
  EXPECT_EQ(ask(fresh, {{"v", 1}, {"type", "load"}, {"scene", "/nonexistent/scene.yaml"}})["error"]["code"], "bad_scene");

  Session s(kScene, 4096);
  const std::pair<std::string, std::string> cases[] = {
      {"", "bad_json"},
      {"{", "bad_json"},
      {"garbage", "bad_json"},
      {"\xff\xfe not utf-8", "bad_json"},
      {"[1, 2, 3]", "bad_message"},
      {"{\"type\": \"hello\"}", "bad_message"},
      {"{\"v\": \"1\", \"type\": \"hello\"}", "bad_message"},
      {"{\"v\": 2, \"type\": \"hello\"}", "bad_version"},
      {"{\"v\": 1}", "bad_message"},
      {"{\"v\": 1, \"type\": 7}", "bad_message"},
      {"{\"v\": 1, \"type\": \"launch_missiles\"}", "unknown_type"},
      {"{\"v\": 1, \"type\": \"measure\", \"lengths\": [76.0]}", "out_of_order"},  // no target yet
      {"{\"v\": 1, \"type\": \"set_target\"}", "bad_field"},
      {"{\"v\": 1, \"type\": \"set_target\", \"target\": [1, 2]}", "bad_field"},
      {"{\"v\": 1, \"type\": \"set_target\", \"target\": [1, \"x\", 3]}", "bad_field"},
      {"{\"v\": 1, \"type\": \"set_gains\", \"kp\": -1, \"ki\": 0.1}", "bad_field"},
      {"{\"v\": 1, \"type\": \"set_gains\", \"kp\": 0.1}", "bad_field"},
      {"{\"v\": 1, \"type\": \"load\", \"scene\": 3}", "bad_field"},
      {std::string(5000, ' ') + "{}", "too_large"},
      {std::string(2000, '[') + std::string(2000, ']'), "bad_message"},  // deep but within the limit
      {"{\"v\": 1, \"type\": \"hello\", \"x\": 1e999}", "bad_json"},  // a number out of range
  };
  for (const auto& [text, code] : cases) {
    const json r = ask_text(s, text);
    EXPECT_FALSE(r["ok"]) << text.substr(0, 60);
    EXPECT_EQ(r["error"]["code"], code) << text.substr(0, 60) << ": " << r;
    EXPECT_EQ(r["v"], kProtocolVersion);
  }
  EXPECT_EQ(s.errors(), long(std::size(cases)));
  // and it still serves
  const json t = ask(s, {{"v", 1}, {"type", "set_target"}, {"target", kTarget}});
  ASSERT_TRUE(t["ok"]) << t;
  EXPECT_EQ(ask(s, {{"v", 1}, {"type", "measure"}, {"lengths", {1e300}}})["error"]["code"], "bad_field");
  EXPECT_EQ(ask(s, {{"v", 1}, {"type", "measure"}, {"lengths", {-2.0}}})["error"]["code"], "bad_field");
  EXPECT_EQ(ask(s, {{"v", 1}, {"type", "measure"}, {"lengths", {1.0, 2.0}}})["error"]["code"], "bad_field");
  const json m = ask(s, {{"v", 1}, {"type", "measure"}, {"lengths", t["desired"]}});
  EXPECT_TRUE(m["ok"]) << m;
}
