// `lfcvr view`: the main window. It opens a stack (command line, File > Open, a dropped
// file or folder, recent files) on a worker thread with a progress bar that can cancel,
// then drives one ViewerSession from the Qt event loop: a frame whenever the user moved
// the view (the engine's composed frame), and between them idle slices of a few
// milliseconds in which the engine renders the resting full-resolution frame, the
// fallback light field and pages by probability. Nothing it runs on the GUI thread takes
// longer than a slice, except one frame. Files: viewer_window.cpp (layout, menus, loading),
// viewer_loop.cpp (frames, idle, record and replay, exports), viewer_panels.cpp (controls).
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <QMainWindow>
#include <QTimer>

#include "app/viewer/frame_overlay.h"
#include "app/viewer/stack_loader.h"
#include "app/viewer/viewer_session.h"
#include "vtklfc/core/trace/trace.h"

class QAction;
class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QMenu;
class QProgressBar;
class QPushButton;
class QSlider;
class QSpinBox;

namespace lfcvr::viewer {

class FrameWidget;

struct ViewerOptions {
  SessionOptions session;
  LoadRequest load;              ///< path empty: start with an empty window
  double idle_slice_ms = 15.0;   ///< longest idle call between two event-loop turns
  /// The render resolution follows the frame's size on screen (a resize remakes the engine
  /// with the pages kept; the light field stays the one made for the first size). Off:
  /// session.width x session.height throughout (`--size`, scripts, measurements).
  bool follow_window = false;
  double rest_seconds = 0.25;    ///< no input for this long: the user is resting
  bool dialogs = true;           ///< errors in message boxes (off: stderr and last_error)
  bool hud = true;
  bool sources = false;          ///< start in the source-colour view
  std::string play;              ///< trace to replay once loaded
  double play_rate = 1.0;        ///< 1: the trace's own pace; 0: every frame at once
  double play_delay_s = 0.0;     ///< idle (at rest) this long after loading before the replay
  bool baseline = false;         ///< after the replay, replay with VTK full resolution
  std::string record;            ///< write the navigation here on quit
  std::string screenshot;        ///< PNG of the last frame, on quit
  std::string window_shot;       ///< PNG of the whole window, on quit
  std::string compare;           ///< "compare this view" folder, on quit
  bool quit = false;             ///< quit after the replay (or the first resting frame)
  double quit_after_s = 0.0;     ///< with quit and no replay: stay this long after loading
};

/// Figures of a replay (printed by --play ... --quit, shown in the HUD).
struct ReplayFigures {
  std::size_t frames = 0;
  double seconds = 0.0;
  double fps() const { return seconds > 0.0 ? double(frames) / seconds : 0.0; }
  std::vector<double> frame_ms;
};

class ViewerWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit ViewerWindow(const ViewerOptions& options, QWidget* parent = nullptr);
  ~ViewerWindow() override;

  // For scripts and tests.
  void open_stack(const LoadRequest& request);
  /// The reader runs, or the stack it read is being set up for viewing.
  bool loading() const { return loader_ != nullptr || preparing_ != nullptr; }
  /// The reader alone runs (on its worker thread).
  bool reading() const { return loader_ != nullptr; }
  bool ready() const { return session_ != nullptr; }
  ViewerSession* session() { return session_.get(); }
  const lfc::ViewParams& view() const { return view_; }
  void set_view(const lfc::ViewParams& view);
  const lfc::ImageRGBA8& displayed() const { return displayed_; }
  std::uint64_t frames_shown() const { return frames_shown_; }
  const std::string& last_error() const { return last_error_; }
  const std::string& status_text() const { return status_; }
  FrameWidget* frame_widget() { return frame_; }
  QString hud_text() const;
  bool playing() const { return playing_; }
  const ReplayFigures& replay() const { return replay_; }
  const ReplayFigures& baseline() const { return baseline_figures_; }
  void play_trace(const lfc::Trace& trace, double rate);
  void start_recording();
  /// Stops and returns the recorded navigation.
  lfc::Trace stop_recording();
  bool save_screenshot(const std::string& png);
  bool save_window_shot(const std::string& png);
  /// Composed frame, full-resolution frame, SSIM map and score of the current view.
  bool compare_view(const std::string& folder);
  /// The exit code a --quit run ends with (0 unless loading or a replay failed).
  int exit_code() const { return exit_code_; }

 Q_SIGNALS:
  void stack_ready();
  void load_failed(const QString& message);
  void replay_finished();

 protected:
  void closeEvent(QCloseEvent* event) override;
  void dragEnterEvent(QDragEnterEvent* event) override;
  void dropEvent(QDropEvent* event) override;
  void keyPressEvent(QKeyEvent* event) override;

 private:
  // viewer_window.cpp
  void build_menus();
  void build_status_bar();
  void poll_loader();
  // A load in progress, reading or being set up, is dropped (the reader joined).
  void drop_load();
  // A read stack: its session is made a step per poll (prepare_step), then installed.
  void begin_install(std::shared_ptr<LoadedStack> stack);
  void prepare_step();
  void install_stack();
  void fail(const std::string& message);
  /// A stack that could not be opened: the message, exit code 1, the signal, and quit
  /// when scripted.
  void load_failure(const std::string& message);
  void say(const std::string& message);
  void add_recent(const QString& path);
  void refresh_recent_menu();
  void open_file_dialog(bool folder);
  void play_file_dialog();
  void finish_if_quitting();
  // viewer_loop.cpp
  void tick();
  void play_step();
  void finish_replay();
  void show_frame(bool moving);
  void note_input();
  void orbit(double d_azimuth, double d_elevation);
  void zoom(double steps);
  void reset_view();
  void snap_to_axis(int axis, bool negative);
  void update_hud();
  void update_fallback_progress(std::uint32_t filled);
  void wake();
  /// The frame's size on screen in device pixels, capped (follow_window).
  void window_render_size(int& width, int& height) const;
  void apply_window_size();
  // viewer_panels.cpp
  QWidget* build_controls();
  void sync_controls_to_stack();
  void apply_transfer_function();
  void apply_blend_mode();
  void apply_strategy();
  void reload_with_selection();
  void on_focus_aperture();
  /// The channel the appearance controls edit: the chosen one in a composite, else 0.
  int active_channel() const;
  void sync_appearance_to_channel();

  ViewerOptions options_;
  FrameWidget* frame_ = nullptr;
  QLabel* hud_ = nullptr;
  QLabel* status_label_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QPushButton* cancel_ = nullptr;
  QMenu* recent_menu_ = nullptr;
  QAction* hud_action_ = nullptr;
  QAction* sources_action_ = nullptr;
  QAction* record_action_ = nullptr;
  // Controls.
  QLabel* stack_label_ = nullptr;
  QSpinBox* channel_ = nullptr;
  QCheckBox* composite_ = nullptr;
  QSpinBox* time_ = nullptr;
  QComboBox* preset_ = nullptr;
  QComboBox* blend_ = nullptr;
  QSlider* window_lo_ = nullptr;
  QSlider* window_hi_ = nullptr;
  QLabel* window_label_ = nullptr;
  QDoubleSpinBox* spacing_[3] = {};
  QSlider* focus_ = nullptr;
  QSlider* aperture_ = nullptr;
  QComboBox* strategy_ = nullptr;
  QComboBox* budget_ = nullptr;
  bool syncing_ = false;  // controls being set from the stack: no apply

  QTimer tick_timer_, load_timer_, tf_timer_, resize_timer_;
  std::unique_ptr<StackLoader> loader_;
  std::shared_ptr<LoadedStack> stack_;
  std::unique_ptr<ViewerSession> session_;
  // The next stack's session while it is set up (the current one stays on screen).
  std::shared_ptr<LoadedStack> preparing_stack_;
  std::unique_ptr<ViewerSession> preparing_;

  using Clock = std::chrono::steady_clock;
  Clock::time_point t0_ = Clock::now();
  Clock::time_point last_input_ = Clock::now();
  lfc::ViewParams view_, home_view_;
  bool dirty_ = false;        // the view changed since the last frame
  bool shown_at_rest_ = false;
  lfc::ImageRGBA8 displayed_;
  std::string scale_label_;
  std::uint64_t frames_shown_ = 0;
  std::deque<std::pair<double, double>> recent_frames_;  // (time s, frame ms)
  std::deque<std::pair<double, std::uint64_t>> recent_pages_;  // (time s, pages rendered)
  double hud_updated_s_ = -1.0;  // now_s() of the last HUD update
  bool present_error_said_ = false;  // the frame widget cannot draw, and the user was told
  std::string last_error_, status_;
  bool quit_pending_ = false;
  bool fallback_progress_shown_ = false;
  int exit_code_ = 0;

  // Record and replay.
  bool recording_ = false;
  lfc::Trace recorded_;
  double record_t0_ = 0.0;
  bool playing_ = false;
  bool playing_baseline_ = false;
  lfc::Trace play_;
  std::size_t play_next_ = 0;
  double play_rate_ = 1.0;
  Clock::time_point play_t0_;
  ReplayFigures replay_, baseline_figures_;

  double now_s() const;
};

}  // namespace lfcvr::viewer
