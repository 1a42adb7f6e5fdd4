// The clock idle-time deadlines are measured on. The viewer and wall-clock sessions use
// the real clock; a reproducible session uses a model clock that advances only by what the
// engine's work is charged (texels and renders at a fixed rate), so the same inputs give
// the same pages rendered on any machine.
#pragma once

#include <chrono>
#include <cstdint>

namespace lfc::engine {

class WorkClock {
 public:
  virtual ~WorkClock() = default;
  /// Milliseconds since some fixed origin.
  virtual double now_ms() const = 0;
  /// Work just done: `renders` volume renders of `texels` texels in all.
  virtual void charge(std::uint64_t renders, std::uint64_t texels) = 0;
  /// True when the clock is the model (deterministic).
  virtual bool modelled() const = 0;
};

class WallClock final : public WorkClock {
 public:
  double now_ms() const override {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - origin_)
        .count();
  }
  void charge(std::uint64_t, std::uint64_t) override {}
  bool modelled() const override { return false; }

 private:
  std::chrono::steady_clock::time_point origin_ = std::chrono::steady_clock::now();
};

/// time = renders * ms_per_render + texels / texels_per_ms, nothing else.
class ModelClock final : public WorkClock {
 public:
  ModelClock(double texels_per_ms, double ms_per_render)
      : texels_per_ms_(texels_per_ms), ms_per_render_(ms_per_render) {}
  double now_ms() const override { return now_; }
  void charge(std::uint64_t renders, std::uint64_t texels) override {
    now_ += double(renders) * ms_per_render_ + double(texels) / texels_per_ms_;
  }
  bool modelled() const override { return true; }
  double texels_per_ms() const { return texels_per_ms_; }
  double ms_per_render() const { return ms_per_render_; }

 private:
  double texels_per_ms_, ms_per_render_;
  double now_ = 0.0;
};

}  // namespace lfc::engine
