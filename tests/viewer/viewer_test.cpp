// The Qt viewer under Xvfb, driven as a user would (QTest mouse events) and through the
// window's script interface: stacks open and show a frame, drags move the view and the
// frames, the cache fills at idle time, bad files give an error message, closing mid-load
// leaves nothing running, and the event loop stays responsive while loading and idling.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <QApplication>
#include <QElapsedTimer>
#include <QSurfaceFormat>
#include <QTest>
#include <QTimer>

#include "app/viewer/frame_widget.h"
#include "app/viewer/viewer_window.h"
#include "vtklfc/core/trace/trace_json.h"
#include "vtklfc/io/image_io.h"
#include "vtklfc/io/lightfield_store.h"
#include "vtklfc/io/zstack_reader.h"
#include "vtklfc/io/zstack_sample.h"
#include "vtklfc/vtk/lightfield_build.h"
#include "vtklfc/vtk/scene_store.h"

#include <tiffio.h>

namespace fs = std::filesystem;
using lfcvr::viewer::FrameOrigin;
using lfcvr::viewer::LoadRequest;
using lfcvr::viewer::ShownFrame;
using lfcvr::viewer::ViewerOptions;
using lfcvr::viewer::ViewerWindow;

namespace {

const std::string kStacks = std::string(LFC_SHARED_DATA_DIR) + "/stacks";
const std::string kBad = std::string(LFC_SHARED_DATA_DIR) + "/bad";

// One QApplication for the process, made on first use (after the Xvfb environment set
// DISPLAY) and never destroyed: VTK's and Qt's exit-time teardown order is not ours.
QApplication& app() {
  static QApplication* a = [] {
    QSurfaceFormat::setDefaultFormat(lfcvr::viewer::FrameWidget::surface_format());
    static int argc = 1;
    static char name[] = "viewer_test";
    static char* argv[] = {name, nullptr};
    return new QApplication(argc, argv);
  }();
  return *a;
}

// Runs the event loop until `done` or `seconds` pass; true when done.
bool wait_for(const std::function<bool()>& done, double seconds) {
  QElapsedTimer t;
  t.start();
  while (!done()) {
    if (t.elapsed() > seconds * 1000.0) return false;
    QCoreApplication::processEvents(QEventLoop::AllEvents, 10);
  }
  return true;
}

void spin(double seconds) { wait_for([] { return false; }, seconds); }

// Share of pixels brighter than a few levels (the frames are opaque over black).
double lit_fraction(const lfc::ImageRGBA8& img) {
  if (img.empty()) return 0.0;
  std::size_t lit = 0;
  for (std::size_t i = 0; i < img.pixels.size(); i += 4)
    if (img.pixels[i] + img.pixels[i + 1] + img.pixels[i + 2] > 12) ++lit;
  return double(lit) / double(img.pixels.size() / 4);
}

ViewerOptions test_options() {
  ViewerOptions o;
  o.session.width = 320;
  o.session.height = 180;
  o.session.cameras = 32;
  o.session.cache_size = "64MB";
  o.session.backend = "cpu";
  o.dialogs = false;
  return o;
}

class Viewer : public ::testing::Test {
 protected:
  void SetUp() override {
    app();
    dir_ = fs::temp_directory_path() / ("lfcvr_viewer_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::string synthetic(std::int64_t nx = 96, std::int64_t ny = 96, std::int64_t nz = 24) {
    const std::string p = path("synthetic.tif");
    lfc::io::SampleOptions s;
    s.nx = nx;
    s.ny = ny;
    s.nz = nz;
    lfc::io::write_sample_stack(p, s);
    return p;
  }

  // Opens `stack` and waits for the first full-resolution frame at rest.
  static bool open_and_rest(ViewerWindow& w, const std::string& stack, double seconds = 60.0) {
    LoadRequest r;
    r.path = stack;
    w.open_stack(r);
    // The previous stack stays on screen while the next one loads.
    if (!wait_for([&] { return !w.loading(); }, seconds)) return false;
    if (!w.ready() || !w.last_error().empty()) return false;
    return wait_for([&] {
      return w.session()->engine().full_frame_valid_for(w.view()) && w.frames_shown() >= 2;
    }, seconds);
  }

  fs::path dir_;
};

TEST(ViewerSmoke, NeedsNoStackToStart) {
  app();
  ViewerWindow w(test_options());
  w.show();
  spin(0.2);
  EXPECT_FALSE(w.ready());
  EXPECT_TRUE(w.last_error().empty());
  EXPECT_NE(w.status_text().find("Open a microscope stack"), std::string::npos);
}

// The GLSL presenter: what reaches the framebuffer is the premultiplied frame over black,
// fitted with its aspect kept (a square frame in a 2:1 widget: black bars left and right).
TEST_F(Viewer, PresenterDrawsTheFrameOverBlackWithItsAspectKept) {
  lfcvr::viewer::FrameWidget widget;
  widget.resize(200, 100);
  widget.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&widget));
  for (const int image_w : {200, 100}) {
    SCOPED_TRACE(image_w);
    lfc::ImageRGBA8 img(image_w, 100);
    std::uint32_t seed = 12345u;
    auto next = [&seed] { return (seed = seed * 1664525u + 1013904223u) >> 24; };
    for (std::size_t i = 0; i < img.pixels.size(); i += 4) {
      const std::uint32_t a = next();
      for (int c = 0; c < 3; ++c) img.pixels[i + c] = std::uint8_t(next() * a / 255u);  // premultiplied
      img.pixels[i + 3] = std::uint8_t(a);
    }
    widget.show_image(img);
    spin(0.2);
    ASSERT_TRUE(widget.present_error().empty()) << widget.present_error();
    const QImage shot = widget.grabFramebuffer().convertToFormat(QImage::Format_RGBA8888);
    ASSERT_EQ(shot.width(), 200);
    ASSERT_EQ(shot.height(), 100);
    const int x0 = (200 - image_w) / 2;
    int worst = 0;
    for (int y = 0; y < 100; ++y)
      for (int x = 0; x < 200; ++x) {
        const std::uint8_t* got = shot.constScanLine(y) + 4 * x;
        const bool inside = x >= x0 && x < x0 + image_w;
        for (int c = 0; c < 3; ++c) {
          const int want = inside ? img.at(x - x0, y)[c] : 0;
          worst = std::max(worst, std::abs(int(got[c]) - want));
        }
      }
    EXPECT_LE(worst, 1) << "largest difference in a channel, of 255";
  }
  EXPECT_EQ(widget.images_shown(), 2);
}

TEST_F(Viewer, OpensASyntheticStackAndShowsAFrameThatIsNotBlank) {
  ViewerWindow w(test_options());
  w.show();
  ASSERT_TRUE(open_and_rest(w, synthetic())) << w.last_error();
  EXPECT_GT(lit_fraction(w.displayed()), 0.01);
  EXPECT_GT(w.frame_widget()->images_shown(), 0);
  ASSERT_TRUE(w.save_screenshot(path("shot.png")));
  EXPECT_GT(fs::file_size(path("shot.png")), 1000u);
  ASSERT_TRUE(w.save_window_shot(path("window.png")));
  EXPECT_GT(fs::file_size(path("window.png")), 1000u);
  EXPECT_NE(w.hud_text().indexOf("fps"), -1);
}

TEST_F(Viewer, OpensEveryStackOfTheSharedData) {
  if (!fs::is_directory(kStacks)) GTEST_SKIP() << kStacks << " absent";
  std::vector<std::string> stacks;
  for (const auto& e : fs::directory_iterator(kStacks)) stacks.push_back(e.path().string());
  std::sort(stacks.begin(), stacks.end());
  ASSERT_FALSE(stacks.empty());
  ViewerWindow w(test_options());
  w.show();
  for (const std::string& s : stacks) {
    SCOPED_TRACE(s);
    ASSERT_TRUE(open_and_rest(w, s)) << w.last_error();
    EXPECT_NE(w.windowTitle().toStdString().find(fs::path(s).filename().string()), std::string::npos);
    EXPECT_GT(lit_fraction(w.displayed()), 0.001) << s << ": the resting frame is black";
    // The reader's notes reach the status line (drosophila's ImageJ metadata has no z
    // spacing: 1 micron is assumed, which the user must know).
    if (s.find("drosophila") != std::string::npos) {
      EXPECT_NE(w.status_text().find("note: no z spacing"), std::string::npos) << w.status_text();
    }
  }
}

// An ImageJ hyperstack of two channels (planes in ImageJ's channel-fastest order): channel
// 0 a blob on the left, channel 1 a blob on the right.
void write_two_channel_stack(const std::string& path, int n) {
  TIFF* t = TIFFOpen(path.c_str(), "w");
  ASSERT_NE(t, nullptr);
  const std::string desc = "ImageJ=1.53t\nimages=" + std::to_string(2 * n) +
                           "\nchannels=2\nslices=" + std::to_string(n) +
                           "\nhyperstack=true\nmode=composite\n";
  std::vector<std::uint16_t> row(std::size_t(n) * 1);
  for (int z = 0; z < n; ++z)
    for (int c = 0; c < 2; ++c) {
      TIFFSetField(t, TIFFTAG_IMAGEWIDTH, n);
      TIFFSetField(t, TIFFTAG_IMAGELENGTH, n);
      TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 16);
      TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
      TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
      TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
      TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, n);
      if (z == 0 && c == 0) TIFFSetField(t, TIFFTAG_IMAGEDESCRIPTION, desc.c_str());
      const double cx = c == 0 ? 0.3 * n : 0.7 * n, h = 0.5 * n;
      for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
          const double r2 = (x - cx) * (x - cx) + (y - h) * (y - h) + (z - h) * (z - h);
          row[std::size_t(x)] = std::uint16_t(r2 < 0.04 * n * n ? 3000.0 * (1.0 - r2 / (0.04 * n * n)) : 0.0);
        }
        TIFFWriteScanline(t, row.data(), std::uint32_t(y), 0);
      }
      TIFFWriteDirectory(t);
    }
  TIFFClose(t);
}

TEST_F(Viewer, ShowsTheChannelsOfAHyperstackTogether) {
  const std::string stack = path("two_channels.tif");
  write_two_channel_stack(stack, 48);
  ViewerWindow w(test_options());
  w.show();
  LoadRequest r;
  r.path = stack;
  r.composite = true;
  w.open_stack(r);
  ASSERT_TRUE(wait_for([&] { return !w.loading(); }, 60.0));
  ASSERT_TRUE(w.ready()) << w.last_error();
  EXPECT_EQ(w.session()->scene().channel_count(), 2);
  ASSERT_TRUE(wait_for([&] {
    return w.session()->engine().full_frame_valid_for(w.view()) && w.frames_shown() >= 2;
  }, 60.0));
  // Red (channel 0) and green (channel 1) both show, in different pixels.
  std::size_t red = 0, green = 0;
  const lfc::ImageRGBA8& img = w.displayed();
  for (std::size_t i = 0; i < img.pixels.size(); i += 4) {
    if (img.pixels[i] > 40 && img.pixels[i + 1] < img.pixels[i] / 2) ++red;
    if (img.pixels[i + 1] > 40 && img.pixels[i] < img.pixels[i + 1] / 2) ++green;
  }
  EXPECT_GT(red, 50u);
  EXPECT_GT(green, 50u);
}

// A light-field store built for the stack (LoadRequest::light_field): the session starts
// from its cameras, slabs and pages; a change of look drops it for a light field of the
// viewer's own with the same cameras and slabs (the store's windows fit the old look).
TEST_F(Viewer, StartsFromAStoreAndLeavesItWhenTheLookChanges) {
  const std::string stack = synthetic(64, 64, 16);
  lfc::VolumePtr volume = lfc::io::read_stack(stack);
  auto scene = std::make_shared<lfc::scene::VolumeScene>(
      std::vector<lfc::VolumePtr>{volume},
      std::vector<lfc::scene::TransferFunction>{
          lfc::scene::default_transfer_function(*volume, lfc::scene::Preset::Green)});
  lfc::LightFieldSpec spec;
  spec.camera_count = 16;
  spec.slabs = 2;
  spec.viewport_width = 320;
  spec.viewport_height = 180;
  spec.content = scene->content_bounds();
  const lfc::scene::RenderedLightField built = lfc::scene::render_light_field(
      scene, lfc::build_light_field(volume->grid(), spec), lfc::scene::MapperKind::Cpu);
  const std::string store = path("s.lf");
  lfc::io::write_light_field_store(store, built.lf, built.pages, built.fallback,
                                   lfc::scene::store_metadata(*scene));

  ViewerWindow w(test_options());
  w.show();
  LoadRequest r;
  r.path = stack;
  r.light_field = store;
  w.open_stack(r);
  ASSERT_TRUE(wait_for([&] { return !w.loading(); }, 60.0));
  ASSERT_TRUE(w.ready()) << w.last_error();
  EXPECT_EQ(w.session()->light_field().camera_count(), 16u);  // not the options' 32
  EXPECT_EQ(w.session()->light_field().slab_count(), 2u);
  EXPECT_EQ(w.session()->engine().store().stored_count(), built.pages.stored_count());
  EXPECT_EQ(w.session()->options().cameras, 16u);
  EXPECT_TRUE(w.session()->light_field().bounds().size() == built.lf.bounds().size());
  ASSERT_TRUE(wait_for([&] { return w.frames_shown() >= 1; }, 60.0));
  w.session()->invalidate_pages();
  EXPECT_EQ(w.session()->light_field().camera_count(), 16u);
  EXPECT_EQ(w.session()->light_field().slab_count(), 2u);
  EXPECT_EQ(w.session()->engine().store().stored_count(), 0u);
  // The new engine composes frames of the new light field (nothing rendered yet: the
  // preview while moving).
  const ShownFrame& moving = w.session()->frame(w.view(), 1e3, true);
  EXPECT_EQ(moving.origin, FrameOrigin::Engine);
  EXPECT_GT(lit_fraction(moving.colour), 0.01);
}

TEST_F(Viewer, MouseDragChangesTheViewAndTheFrame) {
  ViewerWindow w(test_options());
  w.show();
  ASSERT_TRUE(open_and_rest(w, synthetic())) << w.last_error();
  const lfc::ViewParams before = w.view();
  const lfc::ImageRGBA8 shown = w.displayed();
  const std::uint64_t frames = w.frames_shown();
  QWidget* surface = w.frame_widget();
  const QPoint c = surface->rect().center();
  QTest::mousePress(surface, Qt::LeftButton, Qt::NoModifier, c);
  for (int i = 1; i <= 5; ++i) {
    // QTest::mouseMove warps the X cursor in Qt 5 (no buttons held): send the move.
    const QPoint p = c + QPoint(12 * i, 4 * i);
    QMouseEvent move(QEvent::MouseMove, QPointF(p), QPointF(surface->mapToGlobal(p)),
                     Qt::NoButton, Qt::LeftButton, Qt::NoModifier);
    QApplication::sendEvent(surface, &move);
    spin(0.05);
  }
  QTest::mouseRelease(surface, Qt::LeftButton, Qt::NoModifier, c + QPoint(60, 20));
  ASSERT_TRUE(wait_for([&] { return w.frames_shown() > frames; }, 10.0));
  EXPECT_NE(w.view().azimuth_deg, before.azimuth_deg);
  EXPECT_NE(w.view().elevation_deg, before.elevation_deg);
  EXPECT_NE(w.displayed().pixels, shown.pixels);
  // The wheel zooms in.
  const double distance = w.view().distance;
  QWheelEvent wheel(QPointF(c), QPointF(surface->mapToGlobal(c)), QPoint(), QPoint(0, 120),
                    Qt::NoButton, Qt::NoModifier, Qt::NoScrollPhase, false);
  QApplication::sendEvent(surface, &wheel);
  EXPECT_LT(w.view().distance, distance);
}

TEST_F(Viewer, CacheFillsAtIdleTime) {
  ViewerWindow w(test_options());
  w.show();
  ASSERT_TRUE(open_and_rest(w, synthetic())) << w.last_error();
  lfc::engine::Engine& e = w.session()->engine();
  ASSERT_TRUE(wait_for([&] { return e.stats().pages_rendered > 0 && e.cache().used_slot_count() > 0; },
                       60.0));
  EXPECT_TRUE(wait_for([&] { return e.fallback().complete(); }, 60.0));
  EXPECT_GT(e.store().stored_count(), 0u);
}

// Without --size the render resolution follows the window: a resize remakes the engine at
// the frame's new size in device pixels, keeping the pages rendered so far.
TEST_F(Viewer, RenderSizeFollowsTheWindowAndKeepsThePages) {
  ViewerOptions o = test_options();
  o.follow_window = true;
  ViewerWindow w(o);
  w.resize(900, 500);
  w.show();
  spin(0.2);
  ASSERT_TRUE(open_and_rest(w, synthetic())) << w.last_error();
  const double dpr = w.frame_widget()->devicePixelRatioF();
  auto expected = [&](int px) { return int(std::lround(px * dpr)); };
  // The session starts at the frame's size, not test_options' 320 x 180.
  EXPECT_EQ(w.session()->options().width, expected(w.frame_widget()->width()));
  EXPECT_EQ(w.session()->options().height, expected(w.frame_widget()->height()));
  ASSERT_TRUE(wait_for([&] { return w.session()->engine().store().stored_count() > 0; }, 30.0));
  const std::uint32_t stored = w.session()->engine().store().stored_count();
  const int generation = w.session()->generation();
  w.resize(1100, 650);
  ASSERT_TRUE(wait_for([&] { return w.session()->generation() > generation; }, 10.0));
  const int fw = expected(w.frame_widget()->width()), fh = expected(w.frame_widget()->height());
  EXPECT_EQ(w.session()->options().width, fw);
  EXPECT_EQ(w.session()->options().height, fh);
  EXPECT_GE(w.session()->engine().store().stored_count(), stored);  // pages kept
  ASSERT_TRUE(wait_for([&] { return w.displayed().width == fw && w.displayed().height == fh; }, 20.0));
  EXPECT_GT(lit_fraction(w.displayed()), 0.01);
  // A fixed size (--size) stays put.
  ViewerWindow fixed(test_options());
  fixed.show();
  ASSERT_TRUE(open_and_rest(fixed, synthetic())) << fixed.last_error();
  fixed.resize(1000, 700);
  spin(1.0);
  EXPECT_EQ(fixed.session()->options().width, 320);
  EXPECT_EQ(fixed.session()->generation(), 1);
}

// A stack with more voxels than the first render size shows: a larger size gets a light
// field with finer texels (its pages afresh); a size that needs no finer texels keeps them.
TEST_F(Viewer, ALargerRenderSizeGetsFinerTexelsWhereTheVoxelsAllow) {
  ViewerWindow w(test_options());  // 320 x 180
  w.show();
  ASSERT_TRUE(open_and_rest(w, synthetic(384, 384, 32))) << w.last_error();
  ASSERT_TRUE(wait_for([&] { return w.session()->engine().store().stored_count() > 0; }, 30.0));
  const double texel = w.session()->light_field().texel_size();
  const std::uint32_t cameras = w.session()->light_field().camera_count();
  EXPECT_FALSE(w.session()->set_render_size(640, 360));
  w.set_view(w.view());  // a frame at the new size, then idle time (as after a resize)
  const double finer = w.session()->light_field().texel_size();
  std::printf("texel at 320 x 180: %.4f, at 640 x 360: %.4f (world units)\n", texel, finer);
  EXPECT_LT(finer * lfcvr::viewer::ViewerSession::kFinerTexels, texel);
  EXPECT_EQ(w.session()->light_field().camera_count(), cameras);
  EXPECT_EQ(w.session()->engine().store().stored_count(), 0u);
  ASSERT_TRUE(wait_for([&] { return w.session()->engine().store().stored_count() > 0; }, 60.0));
  const std::uint32_t stored = w.session()->engine().store().stored_count();
  EXPECT_TRUE(w.session()->set_render_size(680, 380));  // about the same texels: kept
  EXPECT_EQ(w.session()->light_field().texel_size(), finer);
  EXPECT_GE(w.session()->engine().store().stored_count(), stored);
}

TEST_F(Viewer, ABadFileGivesAnErrorNotACrash) {
  ViewerWindow w(test_options());
  w.show();
  LoadRequest r;
  r.path = path("does-not-exist.tif");
  w.open_stack(r);
  ASSERT_TRUE(wait_for([&] { return !w.loading(); }, 20.0));
  EXPECT_FALSE(w.ready());
  EXPECT_NE(w.last_error().find("does-not-exist.tif"), std::string::npos) << w.last_error();
  if (fs::is_directory(kBad)) {
    int tried = 0;
    for (const auto& e : fs::recursive_directory_iterator(kBad)) {
      const std::string ext = e.path().extension().string();
      if (!e.is_regular_file() || (ext != ".tif" && ext != ".tiff")) continue;
      r.path = e.path().string();
      w.open_stack(r);
      ASSERT_TRUE(wait_for([&] { return !w.loading(); }, 30.0)) << r.path;
      // Either a readable (if odd) file, or an error that names it.
      if (!w.last_error().empty()) {
        EXPECT_NE(w.last_error().find(e.path().filename().string()), std::string::npos)
            << w.last_error();
      }
      ++tried;
    }
    EXPECT_GT(tried, 5);
  }
  // A bad trace to replay: a message, the viewer goes on.
  const std::string trace = path("bad.json");
  { std::FILE* f = std::fopen(trace.c_str(), "w"); std::fputs("{\"frames\": 3}", f); std::fclose(f); }
  EXPECT_THROW(lfc::read_trace(trace), lfc::Error);
}

TEST_F(Viewer, ClosingMidLoadLeavesNothingRunning) {
  const std::string big = synthetic(512, 512, 64);  // 32 MiB of uint16
  auto w = std::make_unique<ViewerWindow>(test_options());
  w->show();
  LoadRequest r;
  r.path = big;
  w->open_stack(r);
  spin(0.05);
  ASSERT_TRUE(w->loading());
  QElapsedTimer t;
  t.start();
  w->close();  // cancels the reader and joins its thread
  EXPECT_FALSE(w->loading());
  EXPECT_LT(t.elapsed(), 5000);
  w.reset();
  spin(0.1);
  // Closed while the read stack is set up for viewing (its steps run a poll each), and a
  // second stack opened in the middle of that: the first is dropped, the second shown.
  w = std::make_unique<ViewerWindow>(test_options());
  w->show();
  r.path = synthetic(96, 96, 24);
  w->open_stack(r);
  ASSERT_TRUE(wait_for([&] { return !w->reading(); }, 30.0));
  EXPECT_TRUE(w->loading() || w->ready());
  const bool caught_preparing = w->loading();
  w->open_stack(r);
  ASSERT_TRUE(wait_for([&] { return !w->reading(); }, 30.0));
  const bool closed_preparing = w->loading();
  w->close();
  EXPECT_FALSE(w->loading());
  if (closed_preparing) {
    EXPECT_FALSE(w->ready());  // the half-made session is gone
  }
  w.reset();
  spin(0.1);
  if (!caught_preparing || !closed_preparing)
    std::printf("a set-up ended before the test could look (not an error)\n");
}

TEST_F(Viewer, RecordsAndReplaysNavigation) {
  ViewerWindow w(test_options());
  w.show();
  ASSERT_TRUE(open_and_rest(w, synthetic())) << w.last_error();
  w.start_recording();
  lfc::ViewParams v = w.view();
  for (int i = 0; i < 5; ++i) {
    v.azimuth_deg += 3.0;
    w.set_view(v);
    spin(0.05);
  }
  const lfc::Trace t = w.stop_recording();
  ASSERT_GE(t.frames.size(), 3u);
  EXPECT_DOUBLE_EQ(t.frames.front().time_s, 0.0);
  EXPECT_NEAR(t.frames.back().view.azimuth_deg, v.azimuth_deg, 1e-9);
  lfc::write_trace(path("rec.json"), t);
  const lfc::Trace back = lfc::read_trace(path("rec.json"));
  ASSERT_EQ(back.frames.size(), t.frames.size());
  const std::uint64_t frames = w.frames_shown();
  w.play_trace(back, 0.0);
  ASSERT_TRUE(wait_for([&] { return !w.playing(); }, 60.0));
  EXPECT_EQ(w.replay().frames, back.frames.size());
  EXPECT_GE(w.frames_shown(), frames + back.frames.size());
  EXPECT_NEAR(w.view().azimuth_deg, v.azimuth_deg, 1e-9);
}

TEST_F(Viewer, ComparesThisView) {
  ViewerWindow w(test_options());
  w.show();
  ASSERT_TRUE(open_and_rest(w, synthetic())) << w.last_error();
  ASSERT_TRUE(w.compare_view(path("compare"))) << w.last_error();
  for (const char* f : {"composed.png", "full.png", "ssim_map.png", "compare.txt"})
    EXPECT_TRUE(fs::exists(path(std::string("compare/") + f))) << f;
  std::FILE* f = std::fopen(path("compare/compare.txt").c_str(), "r");
  ASSERT_NE(f, nullptr);
  char buf[4096] = {};
  std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  double score = -2.0;
  const char* at = std::strstr(buf, "SSIM composed vs full resolution: ");
  ASSERT_NE(at, nullptr);
  std::sscanf(at + std::strlen("SSIM composed vs full resolution: "), "%lf", &score);
  EXPECT_GT(score, 0.5);
  EXPECT_LE(score, 1.0);
}

// The event loop's latency: a 5 ms timer's largest gap while the stack loads on the worker
// thread, and while the engine idles (fallback, pages, the banded resting frame).
TEST_F(Viewer, EventLoopStaysResponsiveWhileLoadingAndIdling) {
  const std::string stack = synthetic(384, 384, 64);
  ViewerWindow w(test_options());
  w.show();
  spin(0.2);
  QElapsedTimer clock;
  clock.start();
  qint64 last = 0, worst_loading = 0, worst_idle = 0, worst_setup = 0;
  enum class Phase { Loading, Setup, Idle } phase = Phase::Loading;
  QTimer probe;
  bool was_loading = false;
  int ticks = 0;  // the first gap holds open_stack itself (thread start, progress bar shown)
  QObject::connect(&probe, &QTimer::timeout, [&] {
    const qint64 now = clock.elapsed();
    const qint64 gap = now - last;
    last = now;
    // A gap counts as loading when the reader was running at both of its ends (the gaps
    // after it hold the VTK set-up on the GUI thread, measured apart).
    const bool loading_now = w.reading();
    if (phase == Phase::Loading && was_loading && loading_now && ++ticks > 1)
      worst_loading = std::max(worst_loading, gap);
    was_loading = loading_now;
    if (phase == Phase::Idle) worst_idle = std::max(worst_idle, gap);
    // The reader's last gap and the set-up on the GUI thread (VTK's renderer, its first
    // renders, the engine, the first frame): reported.
    if ((phase == Phase::Loading && !loading_now) || phase == Phase::Setup)
      worst_setup = std::max(worst_setup, gap);
  });
  LoadRequest r;
  r.path = stack;
  w.open_stack(r);
  last = clock.elapsed();
  probe.start(5);
  ASSERT_TRUE(wait_for([&] { return !w.loading(); }, 60.0));
  ASSERT_TRUE(w.ready()) << w.last_error();
  phase = Phase::Setup;  // VTK's first renders and the engine: on the GUI thread, once
  ASSERT_TRUE(wait_for([&] { return w.frames_shown() >= 1; }, 60.0));
  spin(0.5);  // past the rest threshold: idle work only from here
  last = clock.elapsed();
  phase = Phase::Idle;
  spin(4.0);
  std::printf("event-loop latency: loading %lld ms, set-up %lld ms, idle %lld ms (full frame, fallback, pages: %llu rendered)\n",
              (long long)worst_loading, (long long)worst_setup, (long long)worst_idle,
              (unsigned long long)w.session()->engine().stats().pages_rendered);
  RecordProperty("worst_gap_loading_ms", int(worst_loading));
  RecordProperty("worst_gap_idle_ms", int(worst_idle));
  RecordProperty("worst_gap_setup_ms", int(worst_setup));
  EXPECT_GT(w.session()->engine().stats().pages_rendered + w.session()->engine().stats().fallback_images, 0u);
  EXPECT_LT(worst_loading, 50);
  // Idle calls are slices of 15 ms; a page, a fallback image or the resting frame that
  // does not fit renders in bands of rows across slices (engine pages_in_bands), so no
  // render is longer than a slice plus one band of the fewest rows. On Mesa's llvmpipe,
  // 2 cores shared with Xvfb and the other tests, the worst gap measured 26-56 ms
  // (2026-12-18, the GLSL presenter, the HUD at 4 Hz; whole-page renders: 97-196 ms); the
  // 50 ms bound is held where VTK renders on a GPU (the device run) and a bound of 100 ms
  // here (docs/viewer.md).
  const std::string gl = w.session()->renderer_description();
  if (gl.find("llvmpipe") != std::string::npos || gl.find("softpipe") != std::string::npos) {
    std::printf("software OpenGL (%s): idle latency %lld ms (50 ms is held on a GPU)\n",
                gl.c_str(), (long long)worst_idle);
    EXPECT_LT(worst_idle, 100);
  } else {
    EXPECT_LT(worst_idle, 50);
  }
}

}  // namespace
