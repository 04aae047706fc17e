// hgpd's flags: the channel flags are validated with a one-line reason.
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include "daemon_options.hpp"

namespace {

// parse_daemon_options on "hgpd --model m.hgp <extra...>".
int parse(std::vector<std::string> extra, hgpd::DaemonOptions* o, std::string* error) {
  std::vector<std::string> words = {"hgpd", "--model", "m.hgp"};
  words.insert(words.end(), extra.begin(), extra.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(&w[0]);
  return hgpd::parse_daemon_options(int(argv.size()), argv.data(), o, error);
}

}  // namespace

TEST_CASE("channels default to HGP_ROLLOUT_REQUEST and HGP_STATUS", "[daemon][options]") {
  hgpd::DaemonOptions o;
  std::string error;
  REQUIRE(parse({}, &o, &error) == 0);
  CHECK(o.request_channel == "HGP_ROLLOUT_REQUEST");
  CHECK(o.status_channel == "HGP_STATUS");
}

TEST_CASE("the channel flags set the group's channels", "[daemon][options]") {
  hgpd::DaemonOptions o;
  std::string error;
  REQUIRE(parse({"--request-channel", "ROBOT1_REQ", "--status-channel", "ROBOT1_STATUS"}, &o, &error) == 0);
  CHECK(o.request_channel == "ROBOT1_REQ");
  CHECK(o.status_channel == "ROBOT1_STATUS");
}

TEST_CASE("bad channel flags are refused with a reason", "[daemon][options]") {
  struct Case {
    std::vector<std::string> flags;
    const char* says;
  };
  const std::string long_name(64, 'a');
  const Case cases[] = {
      {{"--request-channel", "a b"}, "printable"},
      {{"--status-channel", long_name}, "1..63"},
      {{"--request-channel", "X", "--status-channel", "X"}, "must differ"},
      {{"--request-channel", "HGP_STATUS", "--status-channel", "S"}, "another message type"},
      {{"--status-channel", "HGP_ROLLOUT_REQUEST", "--request-channel", "R"}, "another message type"},
      {{"--request-channel", "HGPD_RECEIVER_PROBE"}, "another message type"},
      {{"--request-channel"}, "needs a value"},
  };
  for (const Case& c : cases) {
    hgpd::DaemonOptions o;
    std::string error;
    CHECK(parse(c.flags, &o, &error) == -1);
    INFO(error);
    CHECK(error.find(c.says) != std::string::npos);
    CHECK(error.find('\n') == std::string::npos);
  }
}
