// StageClock: wall-clock seconds per named stage of a run (the desk camera's render, perception,
// physics, the arm...), kept per run in run.json as "stages_s" and summed per config in the
// summary's "where the time goes" table, so that a slower stage shows in the committed results.
#pragma once

#include <chrono>
#include <map>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace hitf {

/// Seconds per stage. Stages timed inside one another count in both (the summary says which).
class StageClock {
 public:
  /// Times its own lifetime into one stage of a clock (or of none, for a null clock).
  class Scope {
   public:
    Scope(StageClock* clock, std::string_view stage) : clock_(clock), stage_(stage), start_(std::chrono::steady_clock::now()) {}
    ~Scope() {
      if (clock_) clock_->Add(stage_, std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
    }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    StageClock* clock_;
    std::string_view stage_;
    std::chrono::steady_clock::time_point start_;
  };

  /// A scope that adds the time until it ends to `stage` (a string that outlives the scope).
  Scope Time(std::string_view stage) { return Scope(this, stage); }
  /// Adds `seconds` to `stage`.
  void Add(std::string_view stage, double seconds);
  /// Adds every stage of `other`.
  StageClock& operator+=(const StageClock& other);
  /// The seconds by stage.
  const std::map<std::string, double, std::less<>>& seconds() const { return seconds_; }
  /// {"stage": seconds, ...}.
  nlohmann::json ToJson() const;
  /// The stages of a ToJson object; throws std::invalid_argument for anything but an object of
  /// non-negative numbers.
  static StageClock FromJson(const nlohmann::json& json);

 private:
  std::map<std::string, double, std::less<>> seconds_;
};

}  // namespace hitf
