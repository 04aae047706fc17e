// fuzz_scenario_json - libFuzzer target for the scenario JSON reader
// (offline_trainer/io/scenario.cpp, parse_scenario). What it accepts must pass
// validate_scenario and format back to text that parses to the same scenario; what it refuses
// must leave the scenario empty and say why in one printable line.
#include <cstdint>
#include <string>

#include "scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  hgp::Scenario scenario;
  std::string error;
  if (!hgp::parse_scenario(text, "fuzz.json", &scenario, &error)) {
    if (error.empty() || scenario.n_x != 0 || !scenario.x0_mean.empty()) __builtin_trap();
    for (char c : error)
      if (c == '\n' || c == '\0' || c == '\x1b') __builtin_trap();
    return 0;
  }
  if (!hgp::validate_scenario(scenario, &error)) __builtin_trap();
  std::string again;
  hgp::Scenario back;
  if (!hgp::format_scenario(scenario, &again, &error) ||
      !hgp::parse_scenario(again, "again.json", &back, &error))
    __builtin_trap();
  if (back.x0_mean != scenario.x0_mean || back.K != scenario.K || back.horizon != scenario.horizon)
    __builtin_trap();
  return 0;
}
