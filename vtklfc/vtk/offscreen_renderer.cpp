#include "vtklfc/vtk/offscreen_renderer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <string>

#include <vtkCamera.h>
#include <vtkFixedPointVolumeRayCastMapper.h>
#include <vtkGPUVolumeRayCastMapper.h>
#include <vtkNew.h>
#include <vtkOpenGLGPUVolumeRayCastMapper.h>
#include <vtkOpenGLRenderWindow.h>
#include <vtkOpenGLState.h>
#include <vtkOutputWindow.h>
#include <vtkPlane.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkVolume.h>
#include <vtkVolumeMapper.h>

#include "vtklfc/core/error.h"
#include "vtklfc/vtk/x_display.h"

namespace lfc::scene {

const char* to_string(MapperKind kind) {
  return kind == MapperKind::Gpu ? "gpu" : "cpu";
}

MapperKind parse_mapper(const std::string& name) {
  if (name == "gpu") return MapperKind::Gpu;
  if (name == "cpu") return MapperKind::Cpu;
  throw Error("unknown mapper '" + name + "' (valid: gpu, cpu)");
}

namespace {

/// VTK reports failures inside rendering (a volume texture too large for the GL, a shader
/// that does not compile) only as text on its output window and then draws nothing. This
/// output window keeps the last error so that render() can throw instead of returning a
/// silently empty picture, and passes all text on to the window it replaces.
class ErrorCapture : public vtkOutputWindow {
 public:
  static ErrorCapture* New() { return new ErrorCapture; }
  vtkTypeMacro(ErrorCapture, vtkOutputWindow)

      /// Installs the capture once per process.
      static ErrorCapture* install() {
    static ErrorCapture* instance = [] {
      ErrorCapture* c = ErrorCapture::New();
      c->previous_ = vtkOutputWindow::GetInstance();
      if (c->previous_) c->previous_->Register(nullptr);
      vtkOutputWindow::SetInstance(c);
      return c;
    }();
    return instance;
  }

  void DisplayErrorText(const char* text) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      last_error_ = text ? text : "";
      ++errors_;
    }
    if (previous_) previous_->DisplayErrorText(text);
  }
  void DisplayText(const char* text) override {
    if (previous_) previous_->DisplayText(text);
  }
  void DisplayWarningText(const char* text) override {
    if (previous_) previous_->DisplayWarningText(text);
  }
  void DisplayGenericWarningText(const char* text) override {
    if (previous_) previous_->DisplayGenericWarningText(text);
  }
  void DisplayDebugText(const char* text) override {
    if (previous_) previous_->DisplayDebugText(text);
  }

  unsigned long errors() const { return errors_.load(); }
  std::string last_error() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_error_;
  }

 private:
  ErrorCapture() = default;
  ~ErrorCapture() override {
    if (previous_) previous_->UnRegister(nullptr);
  }
  vtkOutputWindow* previous_ = nullptr;
  std::atomic<unsigned long> errors_{0};
  std::mutex mutex_;
  std::string last_error_;
};

/// VTK's error text is several lines (source location, object address); keep the message.
std::string vtk_message(const std::string& text) {
  std::string m = text;
  const auto colon = m.find("): ");
  if (colon != std::string::npos) m = m.substr(colon + 3);
  while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
  for (char& c : m)
    if (c == '\n') c = ' ';
  return m;
}

}  // namespace

namespace {

/// Where a texel rectangle of a projective camera lies in VTK's camera model: the camera
/// (mirrored cameras flipped to right-handed), the rectangle's window on the plane at unit
/// depth in VTK view coordinates (x along e_x, y up = -e_y) as window centre + vertical
/// view angle (exact for a plane perpendicular to the view direction and square texels),
/// and the rendered size.
struct PageWindow {
  ProjectiveCamera cam;
  bool mirrored = false;
  double f = 0.0;  ///< distance of the image plane from the eye
  double left = 0.0, right = 0.0, top = 0.0, bottom = 0.0;
  double view_angle = 0.0;  ///< degrees
  int rw = 0, rh = 0;       ///< rendered size (the page plus the padding)
};

void check_render_arguments(const ProjectiveCamera& camera, int w, int h,
                            const RenderQuality& quality) {
  LFC_CHECK_MSG(w > 0 && h > 0 && w <= kMaxRenderSize && h <= kMaxRenderSize,
                "render size " << w << " x " << h << " (1 to " << kMaxRenderSize << " per side)");
  LFC_CHECK_MSG(camera.texel > 0.0 && std::isfinite(camera.texel),
                "camera texel size " << camera.texel);
  LFC_CHECK_MSG(quality.image_sample_distance >= 1.0 && quality.image_sample_distance <= 16.0,
                "image sample distance " << quality.image_sample_distance << " (1 to 16)");
  LFC_CHECK_MSG(quality.sample_distance > 0.0 && quality.sample_distance <= 64.0,
                "sample distance " << quality.sample_distance << " voxels (0 to 64)");
  LFC_CHECK_MSG(quality.volume_downsample >= 1 && quality.volume_downsample <= 16,
                "volume downsample " << quality.volume_downsample << " (1 to 16)");
}

bool near(double a, double b, double tol = 1e-6) {
  return std::abs(a - b) <= tol;
}

/// `pad` extra texels on the right and top (the fixed-point mapper's seams, see render()).
PageWindow page_window(const ProjectiveCamera& camera, const TexelRect& rect, int pad) {
  // The camera basis must be orthonormal with the image plane facing the eye; VTK cameras
  // are right-handed (e_x x e_y = normal), a mirrored one is rendered mirrored and flipped.
  PageWindow pw;
  pw.cam = camera;
  ProjectiveCamera& cam = pw.cam;
  const glm::dvec3 ex = cam.e_x, ey = cam.e_y, n = cam.normal;
  LFC_CHECK_MSG(near(glm::length(ex), 1.0) && near(glm::length(ey), 1.0) &&
                    near(glm::length(n), 1.0) && near(glm::dot(ex, ey), 0.0) &&
                    near(glm::dot(ex, n), 0.0) && near(glm::dot(ey, n), 0.0),
                "projective camera axes are not orthonormal");
  pw.mirrored = glm::dot(glm::cross(ex, ey), n) < 0.0;
  double x0 = rect.x0, x1 = rect.x1, y0 = rect.y0, y1 = rect.y1;
  if (pw.mirrored) {
    cam.e_x = -cam.e_x;
    x0 = -rect.x1;
    x1 = -rect.x0;
  }
  x1 += pad;
  y0 -= pad;
  pw.rw = rect.width() + pad;
  pw.rh = rect.height() + pad;
  const glm::dvec3 to_origin = cam.origin - cam.eye;
  pw.f = glm::dot(to_origin, cam.normal);
  LFC_CHECK_MSG(pw.f > 0.0, "image plane is not in front of the camera eye");
  const double ox = glm::dot(to_origin, cam.e_x), oy = glm::dot(to_origin, cam.e_y);
  const double t = cam.texel;
  pw.left = (ox + x0 * t) / pw.f;
  pw.right = (ox + x1 * t) / pw.f;
  pw.top = -(oy + y0 * t) / pw.f;
  pw.bottom = -(oy + y1 * t) / pw.f;
  const double half_h = 0.5 * (pw.top - pw.bottom);
  pw.view_angle = 2.0 * std::atan(half_h) * 180.0 / M_PI;
  LFC_CHECK_MSG(pw.view_angle > 1e-6 && pw.view_angle < 179.0,
                "page window spans " << pw.view_angle << " degrees (VTK allows up to 179)");
  return pw;
}

double finest_spacing(const VolumeGrid& g) {
  return std::min({g.spacing.x, g.spacing.y, g.spacing.z});
}

}  // namespace

struct OffscreenRenderer::Vtk {
  vtkSmartPointer<vtkRenderWindow> window;
  vtkSmartPointer<vtkRenderer> renderer;
  vtkSmartPointer<vtkVolume> volume;
  /// One mapper per input (full volume, each downsampled copy), so that switching between
  /// full and preview quality does not re-upload the volume to the GPU mapper's texture.
  std::map<vtkImageData*, vtkSmartPointer<vtkVolumeMapper>> mappers;
  vtkNew<vtkUnsignedCharArray> pixels;
  int max_3d_texture = 0;  ///< GL_MAX_3D_TEXTURE_SIZE, queried when the GPU mapper is made

  /// The mapper of `input` (made on first use), set to the quality's sample distances.
  vtkVolumeMapper* mapper_for(vtkImageData* input, MapperKind kind, double step,
                              const RenderQuality& quality);
  vtkSmartPointer<vtkVolumeMapper> make_gpu_mapper(vtkImageData* input);
  /// VTK's camera and window for the page.
  void set_camera(const PageWindow& pw);
  /// The rendered window into a top-down image of w x h (cropping the padding; a mirrored
  /// camera was rendered mirrored).
  ImageRGBA8 read_back(const PageWindow& pw, int w, int h) const;
};

vtkSmartPointer<vtkVolumeMapper> OffscreenRenderer::Vtk::make_gpu_mapper(vtkImageData* input) {
  auto gpu = vtkSmartPointer<vtkGPUVolumeRayCastMapper>::New();
  gpu->AutoAdjustSampleDistancesOff();
  gpu->LockSampleDistanceToInputSpacingOff();
  // A volume larger than the GL's 3D textures (2048 per side on Mesa) is uploaded in
  // blocks; without them VTK draws nothing.
  if (max_3d_texture == 0) {
    if (auto* gl = vtkOpenGLRenderWindow::SafeDownCast(window)) {
      gl->Initialize();
      gl->MakeCurrent();
      constexpr unsigned kMax3dTextureSize = 0x8073;  // GL_MAX_3D_TEXTURE_SIZE
      gl->GetState()->vtkglGetIntegerv(kMax3dTextureSize, &max_3d_texture);
    }
  }
  int dims[3];
  input->GetDimensions(dims);
  if (max_3d_texture > 16) {
    unsigned short parts[3];
    bool split = false;
    for (int a = 0; a < 3; ++a) {
      const int usable = max_3d_texture - 2;  // blocks share a voxel layer
      parts[a] = (unsigned short)(std::min(255, (dims[a] + usable - 1) / usable));
      split |= parts[a] > 1;
    }
    auto* ogl = vtkOpenGLGPUVolumeRayCastMapper::SafeDownCast(gpu);
    if (split && ogl) ogl->SetPartitions(parts[0], parts[1], parts[2]);
  }
  return gpu;
}

vtkVolumeMapper* OffscreenRenderer::Vtk::mapper_for(vtkImageData* input, MapperKind kind,
                                                    double step, const RenderQuality& quality) {
  auto it = mappers.find(input);
  if (it == mappers.end()) {
    vtkSmartPointer<vtkVolumeMapper> m;
    if (kind == MapperKind::Gpu) {
      m = make_gpu_mapper(input);
    } else {
      auto cpu = vtkSmartPointer<vtkFixedPointVolumeRayCastMapper>::New();
      cpu->AutoAdjustSampleDistancesOff();
      cpu->LockSampleDistanceToInputSpacingOff();
      cpu->IntermixIntersectingGeometryOff();  // no geometry: skip reading the z-buffer
      m = cpu;
    }
    m->SetInputData(input);
    m->SetBlendModeToComposite();
    it = mappers.emplace(input, m).first;
  }
  if (auto* gpu = vtkGPUVolumeRayCastMapper::SafeDownCast(it->second)) {
    gpu->SetSampleDistance(float(step));
    gpu->SetImageSampleDistance(float(quality.image_sample_distance));
  } else if (auto* cpu = vtkFixedPointVolumeRayCastMapper::SafeDownCast(it->second)) {
    cpu->SetSampleDistance(float(step));
    cpu->SetInteractiveSampleDistance(float(step));
    cpu->SetImageSampleDistance(float(quality.image_sample_distance));
  }
  return it->second;
}

void OffscreenRenderer::Vtk::set_camera(const PageWindow& pw) {
  const ProjectiveCamera& cam = pw.cam;
  window->SetSize(pw.rw, pw.rh);
  vtkCamera* vc = renderer->GetActiveCamera();
  vc->SetParallelProjection(false);
  vc->SetUseHorizontalViewAngle(false);
  vc->SetPosition(cam.eye.x, cam.eye.y, cam.eye.z);
  const glm::dvec3 focal = cam.eye + pw.f * cam.normal;
  vc->SetFocalPoint(focal.x, focal.y, focal.z);
  vc->SetViewUp(-cam.e_y.x, -cam.e_y.y, -cam.e_y.z);
  vc->SetViewAngle(pw.view_angle);
  // The aspect is given, not computed from the viewport: the fixed-point mapper reads the
  // renderer's aspect through vtkViewport::ComputeAspect, which valgrind shows depending on
  // an uninitialised value on the first frame of a new window; some mapper instances then
  // cast rays for a too-narrow image and cut a slab off the volume (seen here, at random).
  vc->SetUseExplicitAspectRatio(true);
  vc->SetExplicitAspectRatio(double(pw.rw) / double(pw.rh));
  vc->SetWindowCenter((pw.left + pw.right) / (pw.right - pw.left),
                      (pw.top + pw.bottom) / (pw.top - pw.bottom));
  renderer->ResetCameraClippingRange();
}

ImageRGBA8 OffscreenRenderer::Vtk::read_back(const PageWindow& pw, int w, int h) const {
  LFC_CHECK_MSG(pixels->GetNumberOfValues() == vtkIdType(pw.rw) * pw.rh * 4,
                "render window returned " << pixels->GetNumberOfValues() << " values for "
                                          << pw.rw << " x " << pw.rh << " RGBA");
  // VTK reads bottom-up; images are top-down (the padding row is GL row rh - 1, the top).
  ImageRGBA8 out(w, h);
  const unsigned char* src = pixels->GetPointer(0);
  for (int y = 0; y < h; ++y) {
    const unsigned char* row = src + std::size_t(h - 1 - y) * std::size_t(pw.rw) * 4;
    for (int x = 0; x < w; ++x) {
      const int sx = pw.mirrored ? w - 1 - x : x;
      std::copy_n(row + std::size_t(sx) * 4, 4, out.at(x, y));
    }
  }
  return out;
}

OffscreenRenderer::OffscreenRenderer(std::shared_ptr<VolumeScene> scene, MapperKind mapper)
    : scene_(std::move(scene)), mapper_(mapper), vtk_(std::make_unique<Vtk>()) {
  LFC_CHECK_MSG(scene_ != nullptr, "OffscreenRenderer: no scene");
  require_x_display();
  ErrorCapture::install();
  Vtk& v = *vtk_;
  v.window = vtkSmartPointer<vtkRenderWindow>::New();
  v.window->SetOffScreenRendering(1);
  v.window->SetAlphaBitPlanes(1);  // real alpha: pages are composited later
  v.window->SetMultiSamples(0);    // multisampling would blend edge alpha with the clear colour
  v.window->SetSize(64, 64);
  v.renderer = vtkSmartPointer<vtkRenderer>::New();
  v.renderer->SetBackground(0.0, 0.0, 0.0);
  v.renderer->SetBackgroundAlpha(0.0);
  v.renderer->SetUseFXAA(false);
  v.window->AddRenderer(v.renderer);
  v.volume = vtkSmartPointer<vtkVolume>::New();
  v.volume->SetProperty(scene_->property());
  v.renderer->AddVolume(v.volume);
}

OffscreenRenderer::~OffscreenRenderer() = default;

ImageRGBA8 OffscreenRenderer::render(const PinholeCamera& camera, const RenderQuality& quality) {
  TexelRect rect;
  const ProjectiveCamera pc = from_pinhole(camera, &rect);
  return render(pc, rect, quality);
}

ImageRGBA8 OffscreenRenderer::render(const ProjectiveCamera& camera, const TexelRect& rect,
                                     const RenderQuality& quality) {
  const int w = rect.width(), h = rect.height();
  check_render_arguments(camera, w, h, quality);
  // The fixed-point mapper casts no rays for the last column and the top row of the
  // viewport when the volume extends past them (seen as seams between tiled pages), so
  // it renders one texel more on those sides, which read_back crops again.
  const PageWindow pw = page_window(camera, rect, mapper_ == MapperKind::Cpu ? 1 : 0);
  Vtk& v = *vtk_;
  const double step = quality.sample_distance * finest_spacing(scene_->volume().grid());
  vtkVolumeMapper* mapper =
      v.mapper_for(scene_->downsampled(quality.volume_downsample), mapper_, step, quality);
  mapper->SetBlendMode(scene_->blend_mode() == BlendMode::MaximumIntensity
                           ? vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND
                           : vtkVolumeMapper::COMPOSITE_BLEND);
  if (v.volume->GetMapper() != mapper) v.volume->SetMapper(mapper);
  mapper->RemoveAllClippingPlanes();
  for (const ClipPlane& c : clip_) {
    vtkNew<vtkPlane> plane;
    plane->SetOrigin(c.origin.x, c.origin.y, c.origin.z);
    plane->SetNormal(c.normal.x, c.normal.y, c.normal.z);
    mapper->AddClippingPlane(plane);
  }
  v.set_camera(pw);

  ErrorCapture* errors = ErrorCapture::install();
  const unsigned long errors_before = errors->errors();
  const auto start = std::chrono::steady_clock::now();
  v.window->Render();
  v.pixels->Reset();
  v.window->GetRGBACharPixelData(0, 0, pw.rw - 1, pw.rh - 1, /*front=*/0, v.pixels);
  last_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (errors->errors() != errors_before)
    throw Error(std::string("volume rendering failed (") + to_string(mapper_) +
                " mapper): VTK: " + vtk_message(errors->last_error()));
  return v.read_back(pw, w, h);
}

std::string OffscreenRenderer::opengl_renderer() {
  auto* gl = vtkOpenGLRenderWindow::SafeDownCast(vtk_->window);
  if (!gl) return {};
  gl->Initialize();
  gl->MakeCurrent();
  const char* caps = gl->ReportCapabilities();
  const std::string text = caps ? caps : "";
  const std::string key = "OpenGL renderer string:";
  const auto at = text.find(key);
  if (at == std::string::npos) return {};
  std::string line = text.substr(at + key.size(), text.find('\n', at) - at - key.size());
  const auto first = line.find_first_not_of(" \t");
  return first == std::string::npos ? std::string() : line.substr(first);
}

ImageRGBA8 over_background(const ImageRGBA8& image, double r, double g, double b) {
  ImageRGBA8 out(image.width, image.height);
  const double bg[3] = {r, g, b};
  for (std::size_t i = 0; i < image.pixels.size(); i += 4) {
    const double a = image.pixels[i + 3] / 255.0;
    for (int c = 0; c < 3; ++c) {
      const double v = image.pixels[i + c] + (1.0 - a) * 255.0 * std::clamp(bg[c], 0.0, 1.0);
      out.pixels[i + c] = std::uint8_t(std::clamp(std::lround(v), 0l, 255l));
    }
    out.pixels[i + 3] = 255;
  }
  return out;
}

ImageRGBA8 composite_over(const ImageRGBA8& front, const ImageRGBA8& back) {
  LFC_CHECK(front.width == back.width && front.height == back.height);
  ImageRGBA8 out(front.width, front.height);
  for (std::size_t i = 0; i < out.pixels.size(); i += 4) {
    const int keep = 255 - front.pixels[i + 3];
    for (std::size_t c = 0; c < 4; ++c)
      out.pixels[i + c] = std::uint8_t(
          std::min(255, front.pixels[i + c] + (keep * back.pixels[i + c] + 127) / 255));
  }
  return out;
}

}  // namespace lfc::scene
