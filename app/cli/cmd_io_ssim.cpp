// `lfcvr ssim A.png B.png`: mean SSIM of two images (DESIGN.md §3 variant) and the SSIM over
// the object's footprint (alpha > 0 in either image, dilated by the window radius; for two
// opaque images, such as the PNGs lfcvr writes, where either differs from the background),
// optionally the SSIM map as a grey PNG. PNGs written by lfcvr
// hold premultiplied colour; others usually hold straight alpha (--alpha straight). Opaque
// images are the same either way.
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/cli/commands.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/core/metrics/ssim_math.h"
#include "vtklfc/io/image_io.h"

namespace lfcvr {

namespace {

struct SsimArgs {
  std::string a, b, map;
  std::vector<double> background{0.0, 0.0, 0.0};
  double data_range = 255.0;
  std::string alpha = "premultiplied";
  std::string object = "auto";
  bool single = false;
  int repeat = 0;
};

lfc::ImageF luma_of(const lfc::ImageRGBA8& img, const SsimArgs& args, const glm::vec3& bg) {
  if (args.alpha == "premultiplied") return lfc::luminance(img, bg);
  lfc::ImageRGBAF pre(img.width, img.height);
  for (std::size_t i = 0; i < img.pixels.size(); i += 4) {
    const float alpha = img.pixels[i + 3] / 255.f;
    for (int c = 0; c < 3; ++c) pre.pixels[i + c] = img.pixels[i + c] / 255.f * alpha;
    pre.pixels[i + 3] = alpha;
  }
  return lfc::luminance(pre, bg);
}

void run_ssim(const SsimArgs& args) {
  const lfc::ImageRGBA8 a = lfc::io::read_png(args.a);
  const lfc::ImageRGBA8 b = lfc::io::read_png(args.b);
  if (a.width != b.width || a.height != b.height)
    throw lfc::Error("images differ in size: " + args.a + " is " + std::to_string(a.width) + "x" +
                     std::to_string(a.height) + ", " + args.b + " is " + std::to_string(b.width) +
                     "x" + std::to_string(b.height));
  const glm::vec3 bg(float(args.background[0] / 255.0), float(args.background[1] / 255.0),
                     float(args.background[2] / 255.0));
  lfc::SsimOptions options;
  options.data_range = args.data_range;
  options.single_precision = args.single;
  options.full_map = !args.map.empty();
  const lfc::ImageF la = luma_of(a, args, bg), lb = luma_of(b, args, bg);
  const auto opaque = [](const lfc::ImageRGBA8& img) {
    for (std::size_t i = 3; i < img.pixels.size(); i += 4)
      if (img.pixels[i] != 255) return false;
    return true;
  };
  const bool by_background =
      args.object == "background" || (args.object == "auto" && opaque(a) && opaque(b));
  const lfc::ImageGray8 footprint =
      by_background ? lfc::ssim_object_footprint_over(a, b, bg) : lfc::ssim_object_footprint(a, b);
  const lfc::SsimResult r = lfc::ssim(la, lb, footprint, options);
  std::printf("ssim %.9f\n", r.mean);
  std::printf("object_ssim %.9f over %" PRId64 " of %" PRId64 " interior pixels (%.1f %%%s)\n",
              r.object_mean, r.object_pixels, r.interior_pixels,
              100.0 * double(r.object_pixels) / double(r.interior_pixels),
              r.object_pixels == 0 ? "; no object in either image: the frame SSIM" : "");
  std::printf("object: %s, dilated by the %d px window radius\n",
              by_background ? "pixels whose colour differs from the background in either image"
                            : "pixels with alpha > 0 in either image",
              lfc::kSsimRadius);
  std::printf("variant: %s; alpha %s%s\n", lfc::ssim_variant(options, bg).c_str(),
              args.alpha.c_str(), args.single ? "; single precision" : "");
  if (!args.map.empty()) {
    lfc::io::write_png(args.map, lfc::ssim_map_to_gray(r.map));
    std::printf("map: %s (grey = SSIM clamped to [0, 1])\n", args.map.c_str());
  }
  if (args.repeat > 0) {
    options.full_map = false;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < args.repeat; ++i) lfc::ssim(la, lb, options);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf(
        "timing: %d runs of %dx%d, %.3f ms each, %.1f frames/s (one core, luminance "
        "excluded)\n",
        args.repeat, a.width, a.height, 1e3 * s / args.repeat, args.repeat / s);
  }
}

}  // namespace

void add_ssim_command(CLI::App& app) {
  auto args = std::make_shared<SsimArgs>();
  auto* cmd = app.add_subcommand(
      "ssim", "Mean SSIM of two images (11x11 Gaussian window, sigma 1.5, as skimage)");
  cmd->add_option("A", args->a, "First image (PNG)")->required()->check(CLI::ExistingFile);
  cmd->add_option("B", args->b, "Second image (PNG)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--background", args->background,
                  "Background R,G,B (0..255) the images are composited over")
      ->delimiter(',')
      ->expected(3)
      ->check(CLI::Range(0.0, 255.0));
  cmd->add_option("--map", args->map, "Write the SSIM map as a grey PNG");
  cmd->add_option("--data-range", args->data_range, "Data range of the luminance (default 255)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            char* end = nullptr;
            const double v = std::strtod(text.c_str(), &end);
            if (end == text.c_str() || *end != '\0' || !(v > 0.0) || !std::isfinite(v))
              return "must be a positive number, got '" + text + "'";
            return "";
          },
          "POSITIVE"));
  cmd->add_option("--alpha", args->alpha,
                  "How the PNGs store alpha: premultiplied (lfcvr renders) or straight")
      ->check(CLI::IsMember({"premultiplied", "straight"}));
  cmd->add_option("--object", args->object,
                  "The object whose SSIM is reported beside the frame's: alpha (> 0 in either "
                  "image), background (colour differs from --background) or auto (background "
                  "when both images are opaque, else alpha)")
      ->check(CLI::IsMember({"auto", "alpha", "background"}))
      ->capture_default_str();
  cmd->add_flag("--single", args->single, "Accumulate in float (faster, ~1e-5 less exact)");
  cmd->add_option("--repeat", args->repeat, "Also time N more runs and print frames/s")
      ->check(CLI::Range(1, 100000));
  cmd->callback([args] { run_ssim(*args); });
}
LFCVR_COMMAND(add_ssim_command);

}  // namespace lfcvr
