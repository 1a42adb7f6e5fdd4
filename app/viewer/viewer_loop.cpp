// The viewer's loop: frames, idle slices, record and replay, exports.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>

#include <QAction>
#include <QApplication>
#include <QKeyEvent>
#include <QLabel>
#include <QPixmap>
#include <QProgressBar>
#include <QSlider>

#include "app/viewer/frame_widget.h"
#include "app/viewer/viewer_window.h"
#include "vtklfc/core/atomic_file.h"
#include "vtklfc/core/compositor/compositor_cpu.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/core/stats.h"
#include "vtklfc/engine/session.h"
#include "vtklfc/io/image_io.h"

namespace lfcvr::viewer {

void ViewerWindow::wake() {
  if (tick_timer_.interval() != 0) tick_timer_.setInterval(0);
}

void ViewerWindow::window_render_size(int& width, int& height) const {
  // Device pixels, so a HiDPI screen gets its own resolution; capped at 4K (8.3 M pixels)
  // with the aspect kept: the light field and the frames' cost grow with the pixels.
  const double dpr = frame_->devicePixelRatioF();
  double w = std::max(1.0, frame_->width() * dpr), h = std::max(1.0, frame_->height() * dpr);
  const double cap = std::sqrt(3840.0 * 2160.0 / (w * h));
  if (cap < 1.0) {
    w *= cap;
    h *= cap;
  }
  width = std::clamp(int(std::lround(w)), 64, 8192);
  height = std::clamp(int(std::lround(h)), 64, 8192);
}

void ViewerWindow::apply_window_size() {
  if (!options_.follow_window || !session_ || loader_ || preparing_) return;
  if (playing_) {  // a replay keeps its size; resize once it is over
    resize_timer_.start();
    return;
  }
  int w = 0, h = 0;
  window_render_size(w, h);
  const SessionOptions& now = session_->options();
  if (w == now.width && h == now.height) return;
  bool kept = true;
  try {
    kept = session_->set_render_size(w, h);
  } catch (const std::exception& e) {
    fail(e.what());
    return;
  }
  options_.session.width = w;
  options_.session.height = h;
  char buf[200];
  std::snprintf(buf, sizeof buf, "render size %d x %d (%s)", w, h,
                kept ? "the pages rendered so far are kept"
                     : "a light field with finer texels for it: its pages are rendered afresh");
  say(buf);
  note_input();
}

void ViewerWindow::note_input() {
  last_input_ = Clock::now();
  dirty_ = true;
  shown_at_rest_ = false;
  wake();
}

void ViewerWindow::set_view(const lfc::ViewParams& view) {
  view_ = view;
  note_input();
}

void ViewerWindow::orbit(double d_azimuth, double d_elevation) {
  if (!session_ || playing_) return;
  view_.azimuth_deg = lfc::wrap_degrees(view_.azimuth_deg + d_azimuth);
  view_.elevation_deg = std::clamp(view_.elevation_deg + d_elevation, -90.0, 90.0);
  note_input();
}

void ViewerWindow::zoom(double steps) {
  if (!session_ || playing_) return;
  lfc::ViewParams v = view_;
  v.distance = std::clamp(v.distance * std::pow(0.9, steps), 1.05, 50.0);
  const std::string beyond = session_->beyond_light_field(v);
  if (!beyond.empty() && session_->beyond_light_field(view_).empty())
    say("beyond the light field: " + beyond + " The volume renderer draws this view.");
  else if (beyond.empty() && !session_->beyond_light_field(view_).empty())
    say("back within the light field");
  view_ = v;
  note_input();
}

void ViewerWindow::reset_view() {
  if (!session_) return;
  view_ = home_view_;
  note_input();
}

void ViewerWindow::snap_to_axis(int axis, bool negative) {
  if (!session_) return;
  // Looking along +X means the eye on the -X side.
  const double s = negative ? -1.0 : 1.0;
  if (axis == 2) {
    view_.azimuth_deg = 0.0;
    view_.elevation_deg = -90.0 * s;
  } else {
    view_.elevation_deg = 0.0;
    view_.azimuth_deg = axis == 0 ? (negative ? 0.0 : 180.0) : (negative ? 90.0 : -90.0);
  }
  note_input();
}

void ViewerWindow::keyPressEvent(QKeyEvent* event) {
  const bool shift = event->modifiers() & Qt::ShiftModifier;
  switch (event->key()) {
    case Qt::Key_Left:
      orbit(-5.0, 0.0);
      break;
    case Qt::Key_Right:
      orbit(5.0, 0.0);
      break;
    case Qt::Key_Up:
      orbit(0.0, 5.0);
      break;
    case Qt::Key_Down:
      orbit(0.0, -5.0);
      break;
    case Qt::Key_Plus:
    case Qt::Key_Equal:
      zoom(1.0);
      break;
    case Qt::Key_Minus:
      zoom(-1.0);
      break;
    case Qt::Key_F:
      if (focus_) focus_->setValue(focus_->value() + (shift ? -5 : 5));
      break;
    case Qt::Key_A:
      if (aperture_) aperture_->setValue(aperture_->value() + (shift ? -5 : 5));
      break;
    default:
      QMainWindow::keyPressEvent(event);
  }
}

void ViewerWindow::tick() {
  if (!session_) {
    tick_timer_.setInterval(50);
    return;
  }
  try {
    if (playing_) {
      play_step();
      return;
    }
    if (dirty_) {
      dirty_ = false;
      show_frame(true);
      return;
    }
    const bool resting =
        std::chrono::duration<double>(Clock::now() - last_input_).count() > options_.rest_seconds;
    // The resting frame, once ready, in a tick of its own (an idle slice and a frame in one
    // turn of the event loop would block it for both).
    if (resting && !shown_at_rest_ &&
        (session_->full_frame_ready(view_) ||
         !session_->beyond_light_field(view_).empty())) {
      show_frame(false);
      shown_at_rest_ = true;
      if (quit_pending_) {
        quit_pending_ = false;
        if (options_.quit_after_s > 0.0)
          QTimer::singleShot(int(1000 * options_.quit_after_s), this, [this] { finish_if_quitting(); });
        else
          finish_if_quitting();
      }
      return;
    }
    if (!session_->idle_done()) {
      const lfc::engine::IdleResult r = session_->idle(options_.idle_slice_ms, resting);
      if (r.pages_rendered > 0) recent_pages_.emplace_back(now_s(), r.pages_rendered);
    }
    // The HUD at most four times a second from idle ticks: a repaint of a widget over the
    // OpenGL view recomposes the whole window (10-30 ms on Mesa), and its figures change
    // every tick.
    if (now_s() - hud_updated_s_ >= 0.25 || session_->idle_done()) update_hud();
    if (session_->idle_done() && shown_at_rest_) tick_timer_.setInterval(50);
  } catch (const std::exception& e) {
    // A frame or render that failed: say so, stop the loop from repeating it.
    fail(e.what());
    tick_timer_.setInterval(500);
  }
}

void ViewerWindow::show_frame(bool moving) {
  const double t = now_s();
  const ShownFrame& f = session_->frame(view_, t, moving);
  ++frames_shown_;
  recent_frames_.emplace_back(t, f.ms);
  while (!recent_frames_.empty() && recent_frames_.front().first < t - 1.0) recent_frames_.pop_front();
  if (recording_) {
    const double rt = t - record_t0_;
    if (recorded_.frames.empty() || rt > recorded_.frames.back().time_s)
      recorded_.frames.push_back({rt, view_});
  }
  lfc::ImageRGBA8 img = options_.sources && !f.sources.empty()
                            ? lfc::engine::source_view(f.sources)
                            : over_black(f.colour);
  OverlayOptions ov;
  if (stack_ && !stack_->info.calibrated) ov.unit = "px";
  scale_label_ = draw_overlay(img, view_, session_->scene().bounds(), ov);
  displayed_ = std::move(img);
  frame_->show_image(displayed_);
  if (!frame_->present_error().empty() && !present_error_said_) {
    present_error_said_ = true;  // once: it holds for every frame
    fail(frame_->present_error());
  }
  update_hud();
}

QString ViewerWindow::hud_text() const { return hud_->text(); }

void ViewerWindow::update_fallback_progress(std::uint32_t filled) {
  // The fallback light field builds at idle time, image by image: its progress in the
  // status bar until it is complete (the loader's own progress has the bar while it runs).
  if (loader_) return;
  const lfc::FallbackLightField& fb = session_->engine().fallback();
  if (filled == fb.camera_count()) {
    if (fallback_progress_shown_) {
      progress_->setVisible(false);
      progress_->setFormat("%p%");
      fallback_progress_shown_ = false;
    }
    return;
  }
  if (!fallback_progress_shown_) {
    progress_->setFormat("fallback %v / %m");
    progress_->setRange(0, int(fb.camera_count()));
    progress_->setVisible(true);
    fallback_progress_shown_ = true;
  }
  // QProgressBar repaints at once when its text changes (7-13 ms on Mesa under Xvfb): only
  // when the count moved, and queued, so that it is not added to this turn's idle slice.
  if (progress_->value() != int(filled))
    QMetaObject::invokeMethod(progress_, "setValue", Qt::QueuedConnection, Q_ARG(int, int(filled)));
}

void ViewerWindow::update_hud() {
  if (!session_) return;
  hud_updated_s_ = now_s();
  lfc::engine::Engine& e = session_->engine();
  const lfc::FallbackLightField& fb = e.fallback();
  // A camera counts once its fallback image and, with depth layers, its layer exist.
  const lfc::DepthField& depth = fb.depth();
  std::uint32_t filled = 0;
  for (std::uint32_t k = 0; k < fb.camera_count(); ++k)
    filled += fb.filled(k) && (depth.empty() || depth.has_image(k)) ? 1 : 0;
  update_fallback_progress(filled);
  if (!hud_->isVisible()) return;
  const double t = now_s();
  double fps = 0.0, frame_ms = 0.0;
  if (recent_frames_.size() >= 2) {
    const double span = recent_frames_.back().first - recent_frames_.front().first;
    if (span > 0.0) fps = double(recent_frames_.size() - 1) / span;
  }
  if (!recent_frames_.empty()) frame_ms = recent_frames_.back().second;
  while (!recent_pages_.empty() && recent_pages_.front().first < t - 2.0) recent_pages_.pop_front();
  std::uint64_t pages = 0;
  for (const auto& p : recent_pages_) pages += p.second;
  const lfc::PageCache& cache = e.cache();
  const lfc::engine::FrameResult& fr = e.last_frame();
  char buf[1024];
  const std::string origin = session_->beyond_light_field(view_).empty()
                                 ? (fr.full_volume_used ? "full resolution (at rest)" : "composed")
                                 : "volume renderer: beyond the light field";
  std::snprintf(
      buf, sizeof buf,
      "%.1f fps   frame %.1f ms   %s\n"
      "sources  full %.0f%%  light field %.0f%%  fallback %.0f%%  preview %.0f%%   missing ray weight %.1f%%\n"
      "cache    %d / %d pages (%.0f MiB)   stored %u (+%u empty) of %u   fallback %u / %u\n"
      "idle     %.0f pages/s   strategy %s   budget %s   %s\n"
      "view     az %.1f  el %.1f  dist %.2f  focus %.2f  aperture %.2f   scale bar %s",
      fps, frame_ms, origin.c_str(),
      100 * fr.source_fraction(lfc::CompositorSource::FullVolume),
      100 * fr.source_fraction(lfc::CompositorSource::FullLightField),
      100 * fr.source_fraction(lfc::CompositorSource::Fallback),
      100 * fr.source_fraction(lfc::CompositorSource::Preview), 100 * fr.missing_fraction,
      cache.used_slot_count(), cache.slot_count(),
      double(cache.slot_count()) * double(cache.page_bytes()) / (1 << 20), e.store().stored_count(),
      e.store().empty_count(), session_->light_field().layout().page_count(), filled,
      fb.camera_count(), double(pages) / 2.0, session_->options().strategy.c_str(),
      session_->options().budget.c_str(), e.backend().name().c_str(), view_.azimuth_deg,
      view_.elevation_deg, view_.distance, view_.focus, view_.aperture,
      scale_label_.empty() ? "-" : scale_label_.c_str());
  hud_->setText(buf);
  hud_->adjustSize();
}

// ---------------------------------------------------------------- record and replay

void ViewerWindow::start_recording() {
  recorded_ = lfc::Trace{};
  recorded_.name = "recording";
  recorded_.frame_rate = 60.0;
  record_t0_ = now_s();
  recording_ = true;
  if (record_action_) record_action_->setChecked(true);
  say("recording the navigation");
}

lfc::Trace ViewerWindow::stop_recording() {
  recording_ = false;
  if (record_action_) record_action_->setChecked(false);
  // Shift so the first frame is at 0 (the trace format counts from the start).
  if (!recorded_.frames.empty()) {
    const double t0 = recorded_.frames.front().time_s;
    for (lfc::TraceFrame& f : recorded_.frames) f.time_s -= t0;
  }
  return recorded_;
}

void ViewerWindow::play_trace(const lfc::Trace& trace, double rate) {
  if (!session_) throw lfc::Error("play: no stack is open");
  if (trace.frames.empty()) throw lfc::Error("play: trace '" + trace.name + "' has no frames");
  play_ = trace;
  play_next_ = 0;
  play_rate_ = rate;
  playing_ = true;
  playing_baseline_ = false;
  replay_ = ReplayFigures{};
  play_t0_ = Clock::now();
  say("replaying " + trace.name + " (" + std::to_string(trace.frames.size()) + " frames)");
  wake();
}

void ViewerWindow::play_step() {
  const double elapsed = std::chrono::duration<double>(Clock::now() - play_t0_).count();
  if (play_next_ >= play_.frames.size()) {
    finish_replay();
    return;
  }
  const lfc::TraceFrame& f = play_.frames[play_next_];
  if (!playing_baseline_ && play_rate_ > 0.0 && elapsed < f.time_s / play_rate_) {
    // Ahead of the trace: idle until its next frame (resting when that frame repeats the
    // view or comes after a pause).
    const double left_ms = 1e3 * (f.time_s / play_rate_ - elapsed);
    const bool resting =
        play_next_ > 0 &&
        (lfc::same_view(play_.frames[play_next_ - 1].view, f.view) ||
         f.time_s - play_.frames[play_next_ - 1].time_s > 1.5 / play_.frame_rate);
    session_->idle(std::min(options_.idle_slice_ms, left_ms), resting);
    return;
  }
  view_ = f.view;
  const bool moving = play_next_ == 0 || !lfc::same_view(play_.frames[play_next_ - 1].view, f.view);
  const auto t0 = Clock::now();
  if (playing_baseline_) {
    // Plain VTK full resolution, the same views: the volume renderer alone.
    lfc::ImageRGBA8 img = over_black(session_->render_full(view_));
    displayed_ = std::move(img);
    frame_->show_image(displayed_);
    ++frames_shown_;
  } else {
    show_frame(moving);
  }
  (playing_baseline_ ? baseline_figures_ : replay_)
      .frame_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  ++play_next_;
}

void ViewerWindow::finish_replay() {
  ReplayFigures& fig = playing_baseline_ ? baseline_figures_ : replay_;
  fig.frames = play_next_;
  fig.seconds = std::chrono::duration<double>(Clock::now() - play_t0_).count();
  const char* what = playing_baseline_ ? "VTK full resolution" : "lfcvr engine";
  std::printf("replay %-20s %zu frames in %.2f s: %.1f fps (median frame %.2f ms)\n", what,
              fig.frames, fig.seconds, fig.fps(), lfc::median(fig.frame_ms));
  std::fflush(stdout);
  if (!playing_baseline_ && options_.baseline) {
    playing_baseline_ = true;
    baseline_figures_ = ReplayFigures{};
    play_next_ = 0;
    play_t0_ = Clock::now();
    return;
  }
  playing_ = false;
  playing_baseline_ = false;
  say("replay finished: " + std::to_string(replay_.frames) + " frames, " +
      std::to_string(int(std::lround(replay_.fps()))) + " fps");
  last_input_ = Clock::now();
  shown_at_rest_ = false;
  Q_EMIT replay_finished();
  finish_if_quitting();
}

// ---------------------------------------------------------------- exports

bool ViewerWindow::save_screenshot(const std::string& png) {
  try {
    if (displayed_.empty()) throw lfc::Error(png + ": no frame to save yet");
    lfc::io::write_png(png, displayed_);
    say("wrote " + png);
    return true;
  } catch (const std::exception& e) {
    fail(e.what());
    return false;
  }
}

bool ViewerWindow::save_window_shot(const std::string& png) {
  const QPixmap shot = grab();
  if (shot.isNull() || !shot.save(QString::fromStdString(png), "PNG")) {
    fail(png + ": cannot write the window screenshot");
    return false;
  }
  return true;
}

bool ViewerWindow::compare_view(const std::string& folder) {
  namespace fs = std::filesystem;
  try {
    if (!session_) throw lfc::Error(folder + ": no stack is open");
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (!fs::is_directory(folder)) throw lfc::Error(folder + ": cannot create the folder");
    const lfc::ImageRGBA8 composed = session_->render_composed_without_full_frame(view_, now_s());
    const lfc::engine::FrameResult fr = session_->engine().last_frame();
    const lfc::ImageRGBA8 full = session_->render_full(view_);
    lfc::SsimOptions so;
    so.full_map = true;
    const lfc::SsimResult s = lfc::ssim(composed, full, glm::vec3(0.f), so);
    const std::string d = folder + "/";
    lfc::io::write_png(d + "composed.png", over_black(composed));
    lfc::io::write_png(d + "full.png", over_black(full));
    lfc::io::write_png(d + "ssim_map.png", lfc::ssim_map_to_gray(s.map));
    if (!session_->engine().composed().sources.empty())
      lfc::io::write_png(d + "sources.png", lfc::engine::source_view(session_->engine().composed().sources));
    char buf[1024];
    std::snprintf(buf, sizeof buf,
                  "stack: %s\nview: azimuth %.3f, elevation %.3f, distance %.4f, fov %.2f, focus "
                  "%.4f, aperture %.4f\nframe: %d x %d\nSSIM composed vs full resolution: %.5f "
                  "(object %.5f over %lld pixels)\nsources: full volume %.1f%%, light field "
                  "%.1f%%, fallback %.1f%%, preview %.1f%%; missing ray contribution %.2f%%\n"
                  "SSIM variant: %s\n",
                  stack_ ? stack_->request.path.c_str() : "?", view_.azimuth_deg,
                  view_.elevation_deg, view_.distance, view_.fov_deg, view_.focus, view_.aperture,
                  full.width, full.height, s.mean, s.object_mean, (long long)s.object_pixels,
                  100 * fr.source_fraction(lfc::CompositorSource::FullVolume),
                  100 * fr.source_fraction(lfc::CompositorSource::FullLightField),
                  100 * fr.source_fraction(lfc::CompositorSource::Fallback),
                  100 * fr.source_fraction(lfc::CompositorSource::Preview),
                  100 * fr.missing_fraction, lfc::ssim_variant(so, glm::vec3(0.f)).c_str());
    lfc::write_text_file(d + "compare.txt", buf);
    char msg[128];
    std::snprintf(msg, sizeof msg, "compared this view: SSIM %.4f (wrote %s)", s.mean, folder.c_str());
    say(msg);
    shown_at_rest_ = false;  // the resting frame is shown again
    return true;
  } catch (const std::exception& e) {
    fail(e.what());
    return false;
  }
}

}  // namespace lfcvr::viewer
