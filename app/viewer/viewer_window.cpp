#include "app/viewer/viewer_window.h"

#include <algorithm>
#include <cstdio>
#include <exception>

#include <QAction>
#include <QApplication>
#include <QCloseEvent>
#include <QDockWidget>
#include <QDragEnterEvent>
#include <QDropEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QStatusBar>
#include <QUrl>
#include <QVBoxLayout>

#include "app/viewer/frame_widget.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/trace/trace_json.h"

namespace lfcvr::viewer {

namespace {
constexpr int kMaxRecent = 8;
// The view a stack opens at (and Home returns to); the session's warm-up renders use it
// too, so the first frame shown is one they prepared.
lfc::ViewParams home_view() { return lfc::ViewParams{}; }
}  // namespace

ViewerWindow::ViewerWindow(const ViewerOptions& options, QWidget* parent)
    : QMainWindow(parent), options_(options) {
  setWindowTitle("lfcvr");
  setAcceptDrops(true);
  frame_ = new FrameWidget(this);
  setCentralWidget(frame_);
  hud_ = new QLabel(frame_);
  hud_->setAttribute(Qt::WA_TransparentForMouseEvents);
  hud_->setStyleSheet(
      "QLabel { color: #e8e8e8; background: rgba(0, 0, 0, 150); padding: 6px; "
      "font-family: monospace; font-size: 11px; }");
  hud_->move(8, 8);
  hud_->setVisible(options_.hud);
  build_menus();
  build_status_bar();
  auto* dock = new QDockWidget("Controls", this);
  dock->setObjectName("controls");
  dock->setWidget(build_controls());
  addDockWidget(Qt::RightDockWidgetArea, dock);
  frame_->setMinimumSize(480, 270);
  dock->setMaximumWidth(340);
  resize(std::max(options_.session.width, 640) + 340, std::max(options_.session.height, 360) + 80);

  connect(frame_, &FrameWidget::dragged, this,
          [this](QPoint d, Qt::MouseButtons buttons, Qt::KeyboardModifiers) {
            if (buttons & Qt::RightButton)
              zoom(-d.y() / 40.0);
            else
              orbit(-0.4 * d.x(), 0.4 * d.y());
          });
  connect(frame_, &FrameWidget::wheeled, this, [this](double steps) { zoom(steps); });

  // The loop: a zero-interval timer runs whenever the event loop has nothing else to do;
  // it slows to 50 ms once the engine has nothing left to render. Qt fires due timers in
  // the order of their due times, and a zero timer's next one is the start of the pass
  // that fired it, so it would run again before any timer that came due while it ran:
  // restarted after each turn, it is due from the end of that turn, behind them.
  connect(&tick_timer_, &QTimer::timeout, this, [this] {
    tick();
    if (tick_timer_.isActive() && tick_timer_.interval() == 0) tick_timer_.start();
  });
  tick_timer_.start(0);
  connect(&load_timer_, &QTimer::timeout, this, [this] { poll_loader(); });
  tf_timer_.setSingleShot(true);
  connect(&tf_timer_, &QTimer::timeout, this, [this] { apply_transfer_function(); });
  // A resize remakes the engine: once the window has kept its size for a moment.
  resize_timer_.setSingleShot(true);
  resize_timer_.setInterval(300);
  connect(&resize_timer_, &QTimer::timeout, this, [this] { apply_window_size(); });
  connect(frame_, &FrameWidget::resized, this, [this] {
    if (options_.follow_window) resize_timer_.start();
  });

  say("Open a microscope stack: File > Open, or drop a TIFF or a folder of slices here.");
  if (!options_.load.path.empty()) open_stack(options_.load);
}

ViewerWindow::~ViewerWindow() {
  // The worker joins in its destructor (cancelled first); the session's VTK objects go
  // before the widget's render window.
  drop_load();
  session_.reset();
}

double ViewerWindow::now_s() const {
  return std::chrono::duration<double>(Clock::now() - t0_).count();
}

void ViewerWindow::build_menus() {
  QMenu* file = menuBar()->addMenu("&File");
  file->addAction("&Open stack file...", this, [this] { open_file_dialog(false); },
                  QKeySequence::Open);
  file->addAction("Open slice &folder...", this, [this] { open_file_dialog(true); },
                  QKeySequence("Ctrl+Shift+O"));
  recent_menu_ = file->addMenu("Open &recent");
  refresh_recent_menu();
  file->addSeparator();
  file->addAction("Save &screenshot...", this, [this] {
    const QString f = QFileDialog::getSaveFileName(this, "Save screenshot", "lfcvr.png", "PNG (*.png)");
    if (!f.isEmpty()) save_screenshot(f.toStdString());
  }, QKeySequence("Ctrl+S"));
  file->addAction("&Compare this view...", this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, "Folder for the comparison");
    if (!d.isEmpty()) compare_view(d.toStdString());
  }, QKeySequence("Ctrl+K"));
  file->addSeparator();
  record_action_ = file->addAction("&Record navigation", this, [this](bool on) {
    if (on) {
      start_recording();
      return;
    }
    lfc::Trace t = stop_recording();
    const QString f = QFileDialog::getSaveFileName(this, "Save trace", "navigation.json", "Trace (*.json)");
    if (f.isEmpty()) return;
    try {
      lfc::write_trace(f.toStdString(), t);
      say("wrote " + f.toStdString() + " (" + std::to_string(t.frames.size()) + " frames)");
    } catch (const std::exception& e) {
      fail(e.what());
    }
  }, QKeySequence("Ctrl+R"));
  record_action_->setCheckable(true);
  file->addAction("&Play trace...", this, [this] { play_file_dialog(); }, QKeySequence("Ctrl+P"));
  file->addSeparator();
  file->addAction("&Quit", this, [this] { close(); }, QKeySequence::Quit);

  QMenu* view = menuBar()->addMenu("&View");
  view->addAction("&Reset view", this, [this] { reset_view(); }, QKeySequence("R"));
  const char* names[3] = {"X", "Y", "Z"};
  for (int a = 0; a < 3; ++a) {
    view->addAction(QString("Look along +%1").arg(names[a]), this,
                    [this, a] { snap_to_axis(a, false); }, QKeySequence(names[a]));
    view->addAction(QString("Look along -%1").arg(names[a]), this,
                    [this, a] { snap_to_axis(a, true); },
                    QKeySequence(QString("Shift+%1").arg(names[a])));
  }
  view->addSeparator();
  hud_action_ = view->addAction("&HUD", this, [this](bool on) { hud_->setVisible(on); },
                                QKeySequence("H"));
  hud_action_->setCheckable(true);
  hud_action_->setChecked(options_.hud);
  sources_action_ = view->addAction("&Source colours", this, [this](bool on) {
    options_.sources = on;
    dirty_ = true;
    wake();
  }, QKeySequence("S"));
  sources_action_->setCheckable(true);
  sources_action_->setChecked(options_.sources);
  QMenu* help = menuBar()->addMenu("&Help");
  help->addAction("&Keys", this, [this] {
    QMessageBox::information(
        this, "lfcvr keys",
        "Left drag: orbit. Right drag or wheel: zoom. Arrows: orbit. +/-: zoom.\n"
        "R: reset view. X/Y/Z (Shift: negative): look along an axis.\n"
        "F/Shift+F: focus nearer/farther. A/Shift+A: aperture larger/smaller.\n"
        "H: HUD. S: source colours (green full volume, grey cached light field, blue\n"
        "fallback, red preview, black none). Ctrl+O open, Ctrl+S screenshot, Ctrl+K compare this view,\n"
        "Ctrl+R record, Ctrl+P play a trace, Ctrl+Q quit.");
  });
}

void ViewerWindow::build_status_bar() {
  status_label_ = new QLabel(this);
  statusBar()->addWidget(status_label_, 1);
  progress_ = new QProgressBar(this);
  progress_->setRange(0, 1000);
  progress_->setMaximumWidth(220);
  progress_->setVisible(false);
  statusBar()->addPermanentWidget(progress_);
  cancel_ = new QPushButton("Cancel", this);
  cancel_->setVisible(false);
  connect(cancel_, &QPushButton::clicked, this, [this] {
    if (loader_) loader_->cancel();
  });
  statusBar()->addPermanentWidget(cancel_);
}

void ViewerWindow::say(const std::string& message) {
  status_ = message;
  status_label_->setText(QString::fromStdString(message));
}

void ViewerWindow::fail(const std::string& message) {
  last_error_ = message;
  say("error: " + message);
  std::fprintf(stderr, "lfcvr view: error: %s\n", message.c_str());
  if (options_.dialogs) QMessageBox::critical(this, "lfcvr", QString::fromStdString(message));
}

void ViewerWindow::load_failure(const std::string& message) {
  fail(message);
  exit_code_ = 1;
  Q_EMIT load_failed(QString::fromStdString(message));
  finish_if_quitting();
}

void ViewerWindow::open_stack(const LoadRequest& request) {
  if (playing_) finish_replay();
  drop_load();
  last_error_.clear();
  loader_ = std::make_unique<StackLoader>(request);
  say("opening " + request.path);
  progress_->setFormat("%p%");
  progress_->setRange(0, 1000);
  fallback_progress_shown_ = false;
  progress_->setValue(0);
  progress_->setVisible(true);
  cancel_->setVisible(true);
  load_timer_.start(30);
}

void ViewerWindow::drop_load() {
  loader_.reset();  // a reader still running is cancelled and joined
  preparing_.reset();
  preparing_stack_.reset();
}

void ViewerWindow::poll_loader() {
  if (preparing_) {
    prepare_step();
    return;
  }
  if (!loader_) {
    load_timer_.stop();
    return;
  }
  if (!loader_->finished()) {
    progress_->setValue(int(1000.0 * loader_->progress()));
    say(loader_->stage() + "...");
    return;
  }
  load_timer_.stop();
  progress_->setVisible(false);
  cancel_->setVisible(false);
  std::unique_ptr<StackLoader> done = std::move(loader_);
  if (done->cancelled()) {
    say("loading cancelled");
    return;
  }
  if (!done->result()) {
    load_failure(done->error());
    return;
  }
  begin_install(done->result());
}

void ViewerWindow::begin_install(std::shared_ptr<LoadedStack> stack) {
  // VTK on the GUI thread: the light field's geometry now, then the renderer, its first
  // renders and the engine a step per poll, each a turn of the event loop of its own.
  const lfc::ViewParams home = home_view();
  if (options_.follow_window && frame_->isVisible())
    window_render_size(options_.session.width, options_.session.height);
  try {
    preparing_ = std::make_unique<ViewerSession>(stack->scene, options_.session, home,
                                                 stack->stored.get(), true);
  } catch (const std::exception& e) {
    load_failure(stack->request.path + ": " + e.what());
    return;
  }
  preparing_stack_ = std::move(stack);
  say("preparing the renderer for " + preparing_stack_->request.path + "...");
  load_timer_.start(0);
}

void ViewerWindow::prepare_step() {
  try {
    if (!preparing_->prepare()) return;
  } catch (const std::exception& e) {
    const std::string path = preparing_stack_->request.path;
    drop_load();
    load_timer_.stop();
    load_failure(path + ": " + e.what());
    return;
  }
  load_timer_.stop();
  install_stack();
}

void ViewerWindow::install_stack() {
  std::shared_ptr<LoadedStack> stack = std::move(preparing_stack_);
  const lfc::ViewParams home = home_view();
  session_.reset();
  session_ = std::move(preparing_);
  const bool from_store = stack->stored != nullptr;
  stack->stored.reset();  // its light field, pages and fallback moved into the session
  stack_ = std::move(stack);
  home_view_ = home;
  view_ = home;
  options_.load = stack_->request;
  sync_controls_to_stack();
  const QString path = QString::fromStdString(stack_->request.path);
  add_recent(path);
  setWindowTitle("lfcvr - " + QFileInfo(path).fileName());
  const lfc::VolumeGrid& g = stack_->scene->volume().grid();
  char buf[256];
  const lfc::LightField& lf = session_->light_field();
  const std::string slabs =
      lf.slab_count() > 1 ? " x " + std::to_string(lf.slab_count()) + " slabs" : "";
  std::snprintf(buf, sizeof buf, "%s: %lld x %lld x %lld, read in %.1f s; %u cameras%s%s; %s",
                QFileInfo(path).fileName().toUtf8().constData(), (long long)g.nx,
                (long long)g.ny, (long long)g.nz, stack_->seconds, lf.camera_count(),
                slabs.c_str(), from_store ? " from the light-field store" : "",
                session_->engine().backend().description().c_str());
  if (from_store)
    std::fprintf(stderr, "lfcvr view: light field from %s: %u cameras%s, %u pages stored\n",
                 stack_->request.light_field.c_str(), lf.camera_count(), slabs.c_str(),
                 session_->engine().store().stored_count());
  // The reader's notes (no z spacing, a flat stack, ...) can change what the user is
  // looking at: in the status line, every one in its tooltip and on stderr.
  std::string status = buf, all_notes;
  if (!stack_->store_note.empty()) {
    status += "; " + stack_->store_note;
    all_notes = stack_->store_note;
    std::fprintf(stderr, "lfcvr view: note: %s\n", stack_->store_note.c_str());
  }
  for (const std::string& n : stack_->info.notes) {
    if (all_notes.empty()) status += "; note: " + n;
    all_notes += (all_notes.empty() ? "" : "\n") + n;
    std::fprintf(stderr, "lfcvr view: note: %s: %s\n", stack_->request.path.c_str(), n.c_str());
  }
  say(status);
  status_label_->setToolTip(QString::fromStdString(all_notes));
  dirty_ = true;
  shown_at_rest_ = false;
  last_input_ = Clock::now() - std::chrono::seconds(10);  // at rest: the full frame first
  wake();
  if (!options_.record.empty() && !recording_) start_recording();
  // A resize while the session was being set up: its size follows now.
  if (options_.follow_window) resize_timer_.start();
  Q_EMIT stack_ready();
  if (!options_.play.empty()) {
    const std::string trace = options_.play;
    options_.play.clear();
    QTimer::singleShot(int(1000 * options_.play_delay_s), this, [this, trace] {
      try {
        play_trace(lfc::read_trace(trace), options_.play_rate);
      } catch (const std::exception& e) {
        fail(e.what());
        exit_code_ = 1;
        finish_if_quitting();
      }
    });
  } else if (options_.quit) {
    quit_pending_ = true;
  }
}

void ViewerWindow::finish_if_quitting() {
  if (!options_.quit) return;
  if (!options_.screenshot.empty() && !displayed_.empty()) save_screenshot(options_.screenshot);
  if (!options_.window_shot.empty()) save_window_shot(options_.window_shot);
  if (!options_.compare.empty() && session_) compare_view(options_.compare);
  if (!options_.record.empty() && recording_) {
    try {
      lfc::write_trace(options_.record, stop_recording());
    } catch (const std::exception& e) {
      fail(e.what());
      exit_code_ = 1;
    }
  }
  if (!last_error_.empty()) exit_code_ = std::max(exit_code_, 1);
  QApplication::exit(exit_code_);
}

void ViewerWindow::add_recent(const QString& path) {
  QSettings s("lfcvr", "viewer");
  QStringList recent = s.value("recent").toStringList();
  recent.removeAll(path);
  recent.prepend(path);
  while (recent.size() > kMaxRecent) recent.removeLast();
  s.setValue("recent", recent);
  refresh_recent_menu();
}

void ViewerWindow::refresh_recent_menu() {
  recent_menu_->clear();
  const QStringList recent = QSettings("lfcvr", "viewer").value("recent").toStringList();
  for (const QString& p : recent) {
    recent_menu_->addAction(p, this, [this, p] {
      LoadRequest r = options_.load;
      r.path = p.toStdString();
      r.light_field.clear();  // a store belongs to the stack it was built for
      r.channel = r.time = 0;
      r.spacing.reset();
      r.transfer_function.reset();
      open_stack(r);
    });
  }
  recent_menu_->setEnabled(!recent.isEmpty());
}

void ViewerWindow::open_file_dialog(bool folder) {
  const QString p = folder ? QFileDialog::getExistingDirectory(this, "Open a folder of slices")
                           : QFileDialog::getOpenFileName(this, "Open a stack", QString(),
                                                          "TIFF stacks (*.tif *.tiff *.btf);;All files (*)");
  if (p.isEmpty()) return;
  LoadRequest r;
  r.path = p.toStdString();
  r.preset = options_.load.preset;
  open_stack(r);
}

void ViewerWindow::play_file_dialog() {
  const QString f = QFileDialog::getOpenFileName(this, "Play a trace", QString(), "Trace (*.json)");
  if (f.isEmpty()) return;
  try {
    play_trace(lfc::read_trace(f.toStdString()), 1.0);
  } catch (const std::exception& e) {
    fail(e.what());
  }
}

void ViewerWindow::closeEvent(QCloseEvent* event) {
  tick_timer_.stop();
  load_timer_.stop();
  drop_load();
  event->accept();
}

void ViewerWindow::dragEnterEvent(QDragEnterEvent* event) {
  if (event->mimeData()->hasUrls()) event->acceptProposedAction();
}

void ViewerWindow::dropEvent(QDropEvent* event) {
  const QList<QUrl> urls = event->mimeData()->urls();
  if (urls.isEmpty() || !urls.front().isLocalFile()) return;
  LoadRequest r;
  r.path = urls.front().toLocalFile().toStdString();
  r.preset = options_.load.preset;
  open_stack(r);
  event->acceptProposedAction();
}

}  // namespace lfcvr::viewer
