#include "app/viewer/frame_widget.h"

#include <algorithm>
#include <cstring>

#include <QMouseEvent>
#include <QWheelEvent>
#include <vtkCamera.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkImageActor.h>
#include <vtkImageData.h>
#include <vtkImageMapper3D.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>

namespace lfcvr::viewer {

FrameWidget::FrameWidget(QWidget* parent) : QVTKOpenGLNativeWidget(parent) {
  setRenderWindow(window_.Get());
  window_->AddRenderer(renderer_);
  renderer_->SetBackground(0.0, 0.0, 0.0);
  renderer_->AddActor(actor_);
  actor_->GetMapper()->SetInputData(image_);
  actor_->InterpolateOn();
  renderer_->GetActiveCamera()->ParallelProjectionOn();
  // The view is the light field's, not VTK's camera: no interactor style at all (VTK's
  // default one would also quit on 'q' and move the image).
  if (vtkRenderWindowInteractor* i = window_->GetInteractor()) i->SetInteractorStyle(nullptr);
  setMouseTracking(false);
  setFocusPolicy(Qt::StrongFocus);
}

FrameWidget::~FrameWidget() = default;

void FrameWidget::show_image(const lfc::ImageRGBA8& image) {
  if (image.empty()) return;
  if (image.width != image_w_ || image.height != image_h_) {
    image_->SetDimensions(image.width, image.height, 1);
    image_->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
    image_w_ = image.width;
    image_h_ = image.height;
  }
  // VTK's image rows go bottom-up.
  auto* dst = static_cast<unsigned char*>(image_->GetScalarPointer());
  for (int y = 0; y < image.height; ++y) {
    const std::uint8_t* src = image.at(0, image.height - 1 - y);
    unsigned char* d = dst + std::size_t(y) * image.width * 3;
    for (int x = 0; x < image.width; ++x) {
      d[3 * x] = src[4 * x];
      d[3 * x + 1] = src[4 * x + 1];
      d[3 * x + 2] = src[4 * x + 2];
    }
  }
  image_->Modified();
  fit_camera();
  window_->Render();
  ++shown_;
}

void FrameWidget::fit_camera() {
  if (image_w_ == 0) return;
  vtkCamera* cam = renderer_->GetActiveCamera();
  const double cx = 0.5 * (image_w_ - 1), cy = 0.5 * (image_h_ - 1);
  cam->SetFocalPoint(cx, cy, 0.0);
  cam->SetPosition(cx, cy, 1000.0);
  cam->SetViewUp(0.0, 1.0, 0.0);
  const double aspect = double(std::max(1, width())) / double(std::max(1, height()));
  const double image_aspect = double(image_w_) / double(image_h_);
  // Parallel scale is half the visible height: fit the whole image, keep its aspect.
  cam->SetParallelScale(image_aspect > aspect ? 0.5 * image_w_ / aspect : 0.5 * image_h_);
  renderer_->ResetCameraClippingRange();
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
  QVTKOpenGLNativeWidget::resizeEvent(event);
  fit_camera();
  Q_EMIT resized();
}

}  // namespace lfcvr::viewer
