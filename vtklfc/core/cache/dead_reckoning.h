// Dead reckoning of the camera parameters (paper sec. 3.2.2, eq. 1): from the recent
// parameter history, every parameter's velocity v0 and acceleration c0 at the current
// frame are estimated by finite differences, and future parameter sets are extrapolated as
// a(t) = a0 + v0 t + 1/2 c0 t^2. The azimuth is periodic: its history is unwrapped around
// the current value and predictions are wrapped back into (-180, 180].
#pragma once

#include <cstddef>
#include <vector>

#include "vtklfc/core/trace/trace.h"
#include "vtklfc/core/view.h"

namespace lfc {

/// The last few frames' parameter sets, newest last (what the strategies see of the past).
class ViewHistory {
 public:
  explicit ViewHistory(std::size_t capacity = 4) : capacity_(capacity < 1 ? 1 : capacity) {}
  void push(double time_s, const ViewParams& view);
  void clear() { frames_.clear(); }
  std::size_t size() const { return frames_.size(); }
  bool empty() const { return frames_.empty(); }
  /// The frame `ago` frames back: 0 is the current frame. Requires ago < size().
  const TraceFrame& back(std::size_t ago = 0) const { return frames_[frames_.size() - 1 - ago]; }

 private:
  std::size_t capacity_;
  std::vector<TraceFrame> frames_;
};

/// One parameter's state at the current frame, in units per second (squared).
struct ParamMotion {
  double value = 0.0;
  double velocity = 0.0;
  double acceleration = 0.0;
};

/// True for parameters on a circle (the azimuth).
inline bool is_periodic_param(int i) {
  return i == 0;
}
/// Clamps a parameter set into the valid domain: elevation [-90, 90], distance >= 0.01,
/// fov [0.5, 170], aperture >= 0; the azimuth is wrapped.
void clamp_view(ViewParams& view);
/// `view` with parameter i moved by delta (wrapped and clamped like a prediction).
ViewParams offset_param(const ViewParams& view, int i, double delta);

/// A jump: the view direction moved at least kJumpMinDeg between two frames and more than
/// kJumpStepRatio times its move the frame before (a fast spin keeps its steps; a click to
/// another view after a rest does not). Without a frame before, any such move is a jump.
constexpr double kJumpMinDeg = 20.0;
constexpr double kJumpStepRatio = 4.0;
/// Whether the step from history frame `newer + 1` to `newer` (0: the newest) is a jump.
bool is_view_jump(const ViewHistory& history, std::size_t newer);

/// Motion of every parameter at the newest history frame, from the frames since the last
/// jump (is_view_jump: the motion starts afresh after one). With three or more frames: the
/// derivatives at t0 of the quadratic through the last three (t0, a0), (t1, a1), (t2, a2),
/// so a quadratic path is reproduced exactly at any frame spacing; with two: backward
/// difference velocity, no acceleration; with one: at rest. Frames whose time does not
/// increase are ignored (treated as fewer frames); a derivative that overflows (frames
/// 1e-300 s apart) is zero.
void estimate_motion(const ViewHistory& history, ParamMotion out[ViewParams::kCount]);

/// Parameter set t seconds after the current frame: a0 + v0 t + 1/2 c0 t^2, clamped. Always
/// finite: a parameter whose predicted change is not finite or beyond any navigation (more
/// than a turn of azimuth, 100 bounding radii or camera spacings) drops the acceleration
/// term, then the motion, and is held.
ViewParams extrapolate(const ParamMotion motion[ViewParams::kCount], double t_s);

}  // namespace lfc
