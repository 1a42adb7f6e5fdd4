#include "app/viewer/frame_widget.h"

#include <algorithm>
#include <cstdio>

#include <QMouseEvent>
#include <QOpenGLContext>
#include <QWheelEvent>

// The shaders are a Qt resource of this static library: its initialiser is called by name,
// at global scope.
static void init_shader_resources() { Q_INIT_RESOURCE(shaders); }

namespace lfcvr::viewer {

FrameWidget::FrameWidget(QWidget* parent) : QOpenGLWidget(parent) {
  init_shader_resources();
  setMouseTracking(false);
  setFocusPolicy(Qt::StrongFocus);
}

FrameWidget::~FrameWidget() {
  if (gl_ready_ && context()) {
    makeCurrent();
    release_gl();
    doneCurrent();
  }
}

QSurfaceFormat FrameWidget::surface_format() {
  QSurfaceFormat f;
  f.setRenderableType(QSurfaceFormat::OpenGL);
  f.setVersion(3, 2);
  f.setProfile(QSurfaceFormat::CoreProfile);
  f.setSwapBehavior(QSurfaceFormat::DoubleBuffer);
  f.setRedBufferSize(8);
  f.setGreenBufferSize(8);
  f.setBlueBufferSize(8);
  f.setAlphaBufferSize(8);
  f.setDepthBufferSize(0);
  f.setStencilBufferSize(0);
  return f;
}

void FrameWidget::initializeGL() {
  const QSurfaceFormat f = context()->format();
  if (f.version() < qMakePair(3, 2) || !initializeOpenGLFunctions()) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "the frame needs OpenGL 3.2 core; this context is %d.%d",
                  f.majorVersion(), f.minorVersion());
    error_ = buf;
    std::fprintf(stderr, "lfcvr view: %s\n", error_.c_str());
    return;
  }
  if (!program_.addShaderFromSourceFile(QOpenGLShader::Vertex, ":/shaders/present.vert") ||
      !program_.addShaderFromSourceFile(QOpenGLShader::Fragment, ":/shaders/present.frag") ||
      !program_.link()) {
    error_ = "the frame's shaders do not build: " + program_.log().toStdString();
    std::fprintf(stderr, "lfcvr view: %s\n", error_.c_str());
    return;
  }
  vao_.create();  // a core profile draws nothing without a vertex array bound
  glGenTextures(1, &texture_);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  gl_ready_ = true;
  // The context goes with the widget's window (a re-parent makes a new one).
  connect(context(), &QOpenGLContext::aboutToBeDestroyed, this, [this] {
    makeCurrent();
    release_gl();
    doneCurrent();
  });
  if (!pending_.empty()) {
    upload(pending_);
    pending_ = lfc::ImageRGBA8();
  }
}

void FrameWidget::release_gl() {
  if (!gl_ready_) return;
  glDeleteTextures(1, &texture_);
  texture_ = 0;
  vao_.destroy();
  program_.removeAllShaders();
  gl_ready_ = false;
  image_w_ = image_h_ = 0;
}

void FrameWidget::show_image(const lfc::ImageRGBA8& image) {
  if (image.empty()) return;
  ++shown_;
  if (!gl_ready_) {  // not shown yet: uploaded once the context exists
    if (error_.empty()) pending_ = image;
    update();
    return;
  }
  makeCurrent();
  upload(image);
  doneCurrent();
  update();
}

void FrameWidget::upload(const lfc::ImageRGBA8& image) {
  glBindTexture(GL_TEXTURE_2D, texture_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  if (image.width != image_w_ || image.height != image_h_) {
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, image.width, image.height, 0, GL_RGBA,
                 GL_UNSIGNED_BYTE, image.pixels.data());
    image_w_ = image.width;
    image_h_ = image.height;
  } else {
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, image.width, image.height, GL_RGBA,
                    GL_UNSIGNED_BYTE, image.pixels.data());
  }
}

void FrameWidget::paintGL() {
  if (!gl_ready_) return;
  glClearColor(0.f, 0.f, 0.f, 1.f);
  glClear(GL_COLOR_BUFFER_BIT);
  if (image_w_ == 0) return;
  // Fit the whole frame, aspect kept, centred (in normalised device coordinates).
  const double aspect = double(std::max(1, width())) / double(std::max(1, height()));
  const double image_aspect = double(image_w_) / double(image_h_);
  const float sx = float(image_aspect > aspect ? 1.0 : image_aspect / aspect);
  const float sy = float(image_aspect > aspect ? aspect / image_aspect : 1.0);
  program_.bind();
  program_.setUniformValue("rect", -sx, -sy, sx, sy);
  program_.setUniformValue("frame", 0);
  program_.setUniformValue("background", 0.f, 0.f, 0.f);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, texture_);
  vao_.bind();
  glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  vao_.release();
  program_.release();
}

void FrameWidget::mousePressEvent(QMouseEvent* event) {
  last_pos_ = event->pos();
  dragging_ = true;
  event->accept();
}

void FrameWidget::mouseMoveEvent(QMouseEvent* event) {
  if (!dragging_) return;
  const QPoint delta = event->pos() - last_pos_;
  last_pos_ = event->pos();
  if (!delta.isNull()) Q_EMIT dragged(delta, event->buttons(), event->modifiers());
  event->accept();
}

void FrameWidget::mouseReleaseEvent(QMouseEvent* event) {
  if (dragging_) Q_EMIT drag_finished();
  dragging_ = false;
  event->accept();
}

void FrameWidget::wheelEvent(QWheelEvent* event) {
  Q_EMIT wheeled(event->angleDelta().y() / 120.0);
  event->accept();
}

void FrameWidget::resizeEvent(QResizeEvent* event) {
  QOpenGLWidget::resizeEvent(event);
  Q_EMIT resized();
}

}  // namespace lfcvr::viewer
