// The viewer's controls: stack selection (channel, time point, voxel spacing), how voxels
// look (preset, window, blend mode), the light-field view (focus, aperture) and the cache
// (strategy, upload budget).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSlider>
#include <QSpinBox>
#include <QVBoxLayout>

#include "app/viewer/viewer_window.h"
#include "vtklfc/core/cache/strategy.h"
#include "vtklfc/vtk/transfer_function.h"

namespace lfcvr::viewer {

namespace {
constexpr int kSliderSteps = 1000;

QSlider* make_slider(int lo, int hi) {
  auto* s = new QSlider(Qt::Horizontal);
  s->setRange(lo, hi);
  return s;
}
}  // namespace

QWidget* ViewerWindow::build_controls() {
  auto* root = new QWidget;
  auto* layout = new QVBoxLayout(root);

  auto* stack_box = new QGroupBox("Stack");
  auto* sf = new QFormLayout(stack_box);
  stack_label_ = new QLabel("no stack open");
  stack_label_->setWordWrap(true);
  sf->addRow(stack_label_);
  channel_ = new QSpinBox;
  time_ = new QSpinBox;
  sf->addRow("Channel", channel_);
  composite_ = new QCheckBox("Composite: channels together (up to 4)");
  sf->addRow(composite_);
  sf->addRow("Time point", time_);
  // In a composite the channel chooser picks the channel the appearance controls edit;
  // otherwise the channel to load (applied with the button below).
  connect(channel_, QOverload<int>::of(&QSpinBox::valueChanged), this, [this] {
    if (!syncing_ && stack_ && stack_->request.composite) sync_appearance_to_channel();
  });
  connect(composite_, &QCheckBox::toggled, this, [this] {
    if (!syncing_) reload_with_selection();
  });
  auto* spacing_row = new QHBoxLayout;
  for (auto*& s : spacing_) {
    s = new QDoubleSpinBox;
    s->setDecimals(4);
    s->setRange(1e-4, 1e4);
    s->setSingleStep(0.1);
    spacing_row->addWidget(s);
  }
  sf->addRow("Spacing x y z (µm)", spacing_row);
  auto* apply = new QPushButton("Apply selection and spacing (reloads)");
  sf->addRow(apply);
  connect(apply, &QPushButton::clicked, this, [this] { reload_with_selection(); });
  layout->addWidget(stack_box);

  auto* look_box = new QGroupBox("Appearance (changes invalidate the light field)");
  auto* lf = new QFormLayout(look_box);
  preset_ = new QComboBox;
  for (const std::string& p : lfc::scene::preset_names()) preset_->addItem(QString::fromStdString(p));
  preset_->setCurrentText(QString::fromStdString(options_.load.preset));
  lf->addRow("Colour preset", preset_);
  blend_ = new QComboBox;
  blend_->addItem("composite");
  blend_->addItem("mip");
  lf->addRow("Rendering", blend_);
  window_lo_ = make_slider(0, kSliderSteps);
  window_hi_ = make_slider(0, kSliderSteps);
  window_label_ = new QLabel;
  lf->addRow("Window low", window_lo_);
  lf->addRow("Window high", window_hi_);
  lf->addRow(window_label_);
  layout->addWidget(look_box);
  connect(preset_, &QComboBox::currentTextChanged, this, [this] {
    if (!syncing_) tf_timer_.start(0);
  });
  connect(blend_, &QComboBox::currentTextChanged, this, [this] {
    if (!syncing_) apply_blend_mode();
  });
  // Sliders apply 300 ms after the last move: one invalidation per adjustment.
  for (QSlider* s : {window_lo_, window_hi_})
    connect(s, &QSlider::valueChanged, this, [this] {
      if (!syncing_) tf_timer_.start(300);
    });

  auto* lf_box = new QGroupBox("Light field");
  auto* lff = new QFormLayout(lf_box);
  focus_ = make_slider(-100, 100);
  aperture_ = make_slider(0, 100);
  lff->addRow("Focus", focus_);
  lff->addRow("Aperture", aperture_);
  connect(focus_, &QSlider::valueChanged, this, [this] { on_focus_aperture(); });
  connect(aperture_, &QSlider::valueChanged, this, [this] { on_focus_aperture(); });
  strategy_ = new QComboBox;
  for (const std::string& s : lfc::strategy_names()) strategy_->addItem(QString::fromStdString(s));
  strategy_->setCurrentText(QString::fromStdString(options_.session.strategy));
  budget_ = new QComboBox;
  budget_->setEditable(true);
  for (const char* b : {"16pages", "64pages", "256pages", "1ms", "4ms", "16MB"}) budget_->addItem(b);
  budget_->setCurrentText(QString::fromStdString(options_.session.budget));
  lff->addRow("Strategy", strategy_);
  lff->addRow("Upload budget", budget_);
  connect(strategy_, &QComboBox::currentTextChanged, this, [this] {
    if (!syncing_) apply_strategy();
  });
  connect(budget_, &QComboBox::currentTextChanged, this, [this] {
    if (!syncing_) apply_strategy();
  });
  layout->addWidget(lf_box);
  layout->addStretch(1);
  root->setMinimumWidth(280);
  return root;
}

void ViewerWindow::sync_controls_to_stack() {
  if (!stack_) return;
  syncing_ = true;
  const lfc::io::StackInfo& info = stack_->info;
  const lfc::VolumeGrid& g = stack_->scene->volume().grid();
  char buf[512];
  std::snprintf(buf, sizeof buf, "%s\n%lld x %lld x %lld %s, %lld channel(s), %lld time point(s)%s",
                stack_->request.path.c_str(), (long long)g.nx, (long long)g.ny, (long long)g.nz,
                lfc::to_string(stack_->scene->volume().type()), (long long)info.channels, (long long)info.frames,
                info.calibrated ? "" : "\nno calibration in the file: 1 unit per voxel");
  stack_label_->setText(QString::fromUtf8(buf));
  channel_->setRange(0, int(std::max<std::int64_t>(0, info.channels - 1)));
  channel_->setValue(int(stack_->request.channel));
  time_->setRange(0, int(std::max<std::int64_t>(0, info.frames - 1)));
  time_->setValue(int(stack_->request.time));
  for (int a = 0; a < 3; ++a) spacing_[a]->setValue(g.spacing[a]);
  composite_->setChecked(stack_->request.composite);
  composite_->setEnabled(info.channels > 1 || stack_->request.composite);
  if (stack_->request.composite) channel_->setRange(0, stack_->scene->channel_count() - 1);
  blend_->setCurrentText(lfc::scene::to_string(stack_->scene->blend_mode()));
  focus_->setValue(int(std::lround(100 * view_.focus)));
  aperture_->setValue(int(std::lround(20 * view_.aperture)));
  syncing_ = false;
  sync_appearance_to_channel();
}

int ViewerWindow::active_channel() const {
  if (!stack_ || !stack_->request.composite) return 0;
  return std::clamp(channel_->value(), 0, stack_->scene->channel_count() - 1);
}

void ViewerWindow::sync_appearance_to_channel() {
  if (!stack_) return;
  syncing_ = true;
  const int c = active_channel();
  const lfc::scene::TransferFunction& tf = stack_->scene->transfer_function(c);
  const lfc::scene::Window range = stack_->value_ranges.at(std::size_t(c));
  preset_->setCurrentText(lfc::scene::to_string(tf.preset));
  const double lo = range.lo, span = range.hi - lo;
  auto pos = [&](double v) { return span > 0 ? int(std::lround(kSliderSteps * (v - lo) / span)) : 0; };
  window_lo_->setValue(pos(tf.window.lo));
  window_hi_->setValue(pos(tf.window.hi));
  char buf[160];
  std::snprintf(buf, sizeof buf, "%swindow %.4g .. %.4g (voxels %.4g .. %.4g)",
                stack_->request.composite ? ("channel " + std::to_string(c) + ": ").c_str() : "",
                tf.window.lo, tf.window.hi, range.lo, range.hi);
  window_label_->setText(buf);
  syncing_ = false;
}

void ViewerWindow::apply_transfer_function() {
  if (!session_ || !stack_) return;
  const int c = active_channel();
  lfc::scene::TransferFunction tf = stack_->scene->transfer_function(c);
  try {
    tf.preset = lfc::scene::parse_preset(preset_->currentText().toStdString());
    const lfc::scene::Window range = stack_->value_ranges.at(std::size_t(c));
    const double lo = range.lo, span = range.hi - lo;
    double wlo = lo + span * window_lo_->value() / kSliderSteps;
    double whi = lo + span * window_hi_->value() / kSliderSteps;
    if (!(whi > wlo)) whi = wlo + std::max(1e-6, 1e-3 * span);
    tf.window = {wlo, whi};
    stack_->scene->set_transfer_function(c, tf);
    session_->invalidate_pages();
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "transfer function changed (%s, window %.4g .. %.4g): every page invalidated, "
                  "rebuilding the fallback first",
                  lfc::scene::to_string(tf.preset), wlo, whi);
    say(buf);
    window_label_->setText(QString::asprintf("window %.4g .. %.4g", wlo, whi));
    note_input();
  } catch (const std::exception& e) {
    fail(e.what());
  }
}

void ViewerWindow::apply_blend_mode() {
  if (!session_) return;
  try {
    stack_->scene->set_blend_mode(lfc::scene::parse_blend_mode(blend_->currentText().toStdString()));
    session_->invalidate_pages();
    say(std::string("rendering mode ") + lfc::scene::to_string(stack_->scene->blend_mode()) +
        ": every page invalidated, rebuilding the fallback first");
    note_input();
  } catch (const std::exception& e) {
    fail(e.what());
  }
}

void ViewerWindow::apply_strategy() {
  if (!session_) return;
  try {
    session_->set_strategy(strategy_->currentText().toStdString(),
                           budget_->currentText().toStdString());
    options_.session.strategy = session_->options().strategy;
    options_.session.budget = session_->options().budget;
    say("strategy " + options_.session.strategy + ", upload budget " + options_.session.budget +
        " (pages rendered so far kept)");
    note_input();
  } catch (const std::exception& e) {
    fail(e.what());
  }
}

void ViewerWindow::reload_with_selection() {
  if (!stack_) return;
  LoadRequest r = stack_->request;
  r.composite = composite_->isChecked();
  r.channel = r.composite ? 0 : channel_->value();
  r.time = time_->value();
  r.spacing = glm::dvec3(spacing_[0]->value(), spacing_[1]->value(), spacing_[2]->value());
  r.preset = preset_->currentText().toStdString();
  r.transfer_function.reset();
  open_stack(r);
}

void ViewerWindow::on_focus_aperture() {
  if (syncing_ || !session_) return;
  view_.focus = focus_->value() / 100.0;
  view_.aperture = aperture_->value() / 20.0;
  note_input();
}

}  // namespace lfcvr::viewer
