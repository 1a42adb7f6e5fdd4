// The viewer's drawing surface: a QVTKOpenGLNativeWidget whose VTK renderer shows the
// frame the engine composed (an image, fitted to the widget with its aspect kept). The
// mouse does not drive VTK's camera: drags and the wheel become signals that change the
// light field's view parameters, which is what the engine renders.
#pragma once

#include <QPoint>
#include <QVTKOpenGLNativeWidget.h>
#include <vtkNew.h>

#include "vtklfc/core/image.h"

class vtkGenericOpenGLRenderWindow;
class vtkImageActor;
class vtkImageData;
class vtkRenderer;

namespace lfcvr::viewer {

class FrameWidget : public QVTKOpenGLNativeWidget {
  Q_OBJECT

 public:
  explicit FrameWidget(QWidget* parent = nullptr);
  ~FrameWidget() override;

  /// Shows an opaque RGBA image (row 0 at the top).
  void show_image(const lfc::ImageRGBA8& image);
  int images_shown() const { return shown_; }

 Q_SIGNALS:
  /// A drag moved by `delta` pixels with these buttons held.
  void dragged(QPoint delta, Qt::MouseButtons buttons, Qt::KeyboardModifiers modifiers);
  void drag_finished();
  /// Wheel turned by `steps` notches (positive: away from the user, zoom in).
  void wheeled(double steps);
  /// The widget changed size.
  void resized();

 protected:
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;

 private:
  void fit_camera();

  vtkNew<vtkGenericOpenGLRenderWindow> window_;
  vtkNew<vtkRenderer> renderer_;
  vtkNew<vtkImageData> image_;
  vtkNew<vtkImageActor> actor_;
  int image_w_ = 0, image_h_ = 0;
  int shown_ = 0;
  QPoint last_pos_;
  bool dragging_ = false;
};

}  // namespace lfcvr::viewer
