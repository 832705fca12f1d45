#include "common/stage_clock.h"

#include <stdexcept>

namespace hitf {

void StageClock::Add(std::string_view stage, double seconds) {
  auto it = seconds_.find(stage);
  if (it == seconds_.end()) it = seconds_.emplace(std::string(stage), 0.0).first;
  it->second += seconds;
}

StageClock& StageClock::operator+=(const StageClock& other) {
  for (const auto& [stage, s] : other.seconds_) Add(stage, s);
  return *this;
}

nlohmann::json StageClock::ToJson() const {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [stage, s] : seconds_) out[stage] = s;
  return out;
}

StageClock StageClock::FromJson(const nlohmann::json& json) {
  if (!json.is_object()) throw std::invalid_argument("expected an object of stage: seconds");
  StageClock clock;
  for (const auto& [stage, s] : json.items()) {
    if (!s.is_number() || s.get<double>() < 0) throw std::invalid_argument("stage '" + stage + "': expected seconds (a number >= 0)");
    clock.Add(stage, s.get<double>());
  }
  return clock;
}

}  // namespace hitf
