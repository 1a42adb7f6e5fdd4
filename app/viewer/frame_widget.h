// The viewer's drawing surface: a QOpenGLWidget that shows the frame the engine composed,
// uploaded as a texture and drawn by the GLSL presenter (shaders/present.*), fitted to the
// widget with its aspect kept. The mouse does not drive any renderer's camera: drags and the
// wheel become signals that change the light field's view parameters, which is what the
// engine renders.
#pragma once

#include <string>

#include <QOpenGLFunctions_3_2_Core>
#include <QOpenGLShaderProgram>
#include <QOpenGLVertexArrayObject>
#include <QOpenGLWidget>
#include <QPoint>
#include <QSurfaceFormat>

#include "vtklfc/core/image.h"

namespace lfcvr::viewer {

class FrameWidget : public QOpenGLWidget, protected QOpenGLFunctions_3_2_Core {
  Q_OBJECT

 public:
  explicit FrameWidget(QWidget* parent = nullptr);
  ~FrameWidget() override;

  /// The OpenGL context the presenter needs (3.2 core); set as the application's default
  /// before the first window is made.
  static QSurfaceFormat surface_format();

  /// Shows a premultiplied RGBA image (row 0 at the top) over the background (black).
  void show_image(const lfc::ImageRGBA8& image);
  int images_shown() const { return shown_; }
  /// Why the presenter cannot draw (no OpenGL 3.2, a shader that does not build); empty
  /// when it can.
  const std::string& present_error() const { return error_; }

 Q_SIGNALS:
  /// A drag moved by `delta` pixels with these buttons held.
  void dragged(QPoint delta, Qt::MouseButtons buttons, Qt::KeyboardModifiers modifiers);
  void drag_finished();
  /// Wheel turned by `steps` notches (positive: away from the user, zoom in).
  void wheeled(double steps);
  /// The widget changed size.
  void resized();

 protected:
  void initializeGL() override;
  void paintGL() override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;

 private:
  void upload(const lfc::ImageRGBA8& image);
  void release_gl();

  QOpenGLShaderProgram program_;
  QOpenGLVertexArrayObject vao_;
  GLuint texture_ = 0;
  bool gl_ready_ = false;
  std::string error_;
  lfc::ImageRGBA8 pending_;  // an image shown before the context existed
  int image_w_ = 0, image_h_ = 0;  // the texture's size
  int shown_ = 0;
  QPoint last_pos_;
  bool dragging_ = false;
};

}  // namespace lfcvr::viewer
