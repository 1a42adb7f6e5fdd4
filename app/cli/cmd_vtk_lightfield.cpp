// `lfcvr lightfield build|info|render|curve|fit|bench`: light fields of a z-stack.
//   build   renders every page and the fallback light field through VTK and writes a
//           light-field store (vtklfc/io/lightfield_store.h) atomically; under mpirun the
//           cameras are split over the ranks (vtklfc/distributed, docs/distributed.md);
//   info    prints a store's shape;
//   render  renders a view from a store on the CPU (ray sampling), with an optional
//           partial residency, the source-colour map and the missing-contribution map;
//   curve   SSIM of a view between cameras against the full-resolution VTK rendering,
//           for several camera counts, focal plane and depth layers (docs/lightfield.md);
//   fit     the camera and slab count that reach a target SSIM between cameras (doubling);
//   bench   build, light-field render and VTK render times side by side in one run.
// build, curve, fit and bench need an X display (VTK renders through X here); render and info
// do not.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "app/cli/commands.h"
#include "app/cli/depth_option.h"
#include "vtklfc/vtk/lightfield_fit.h"
#include "app/cli/vtk_cli_common.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/core/view.h"
#include "vtklfc/distributed/launch.h"
#ifdef LFC_HAVE_MPI
#include "vtklfc/distributed/distributed_build.h"
#include "vtklfc/distributed/node_volume.h"
#endif
#include "vtklfc/io/csv.h"
#include "vtklfc/io/image_io.h"
#include "vtklfc/io/lightfield_store.h"
#include "vtklfc/vtk/scene_store.h"
#include "vtklfc/io/svg_chart.h"
#include "vtklfc/io/zstack_reader.h"
#include "vtklfc/vtk/lightfield_build.h"
#include "vtklfc/vtk/lightfield_views.h"
#include "vtklfc/vtk/offscreen_renderer.h"
#include "vtklfc/vtk/page_renderer.h"
#include "vtklfc/vtk/x_display.h"

namespace lfcvr {

namespace {

using namespace vtkcli;

// ------------------------------------------------------------------ build

struct BuildArgs {
  StackArgs stack;
  std::uint32_t cameras = 256;
  std::string parameterization = "spherical";
  std::uint32_t page = 0;
  std::string size = "1280x720";
  std::string mapper = "gpu";
  std::uint32_t fallback_factor = 8;
  double distance = 3.0;
  double fov = 30.0;
  int max_render = 2048;
  std::string out;
  bool force = false;
  std::vector<std::string> displays;  ///< per local rank (--displays)
  std::uint32_t depth_factor = 4;     ///< depth layers (0: none)
  std::string depth_estimate = "half-opacity";
  bool whole_box = false;
  bool no_quartiles = false;
  double target_ssim = 0.0;          ///< > 0: the camera count fitted to this SSIM
  std::uint32_t max_cameras = 4096;  ///< its cap
  std::uint32_t slabs = 1;           ///< depth slabs per camera
  std::uint32_t max_slabs = 0;       ///< > slabs: --target-ssim fits the slab count too
};

lfc::LightFieldSpec build_spec(const BuildArgs& a) {
  int w = 0, h = 0;
  parse_size(a.size, w, h);
  lfc::LightFieldSpec spec;
  spec.parameterization = lfc::parse_parameterization(a.parameterization);
  spec.camera_count = a.cameras;
  spec.viewport_width = w;
  spec.viewport_height = h;
  spec.default_view.distance = a.distance;
  spec.default_view.fov_deg = a.fov;
  spec.page_size = a.page;
  spec.fallback_factor = a.fallback_factor;
  spec.slabs = a.slabs;
  return spec;
}

// Refuses an unusable target before the (long) build.
void check_target(const BuildArgs& a) {
  if (a.max_slabs > 0 && a.max_slabs < a.slabs)
    throw lfc::Error("--max-slabs " + std::to_string(a.max_slabs) + " is below --slabs " +
                     std::to_string(a.slabs));
  if (a.max_slabs > a.slabs && a.target_ssim <= 0.0)
    throw lfc::Error("--max-slabs fits the slab count to --target-ssim: give a target");
  std::error_code ec;
  if (std::filesystem::exists(a.out, ec)) {
    if (!a.force)
      throw lfc::Error(a.out + ": already exists (use --force to replace a light-field store)");
    if (!std::filesystem::exists(std::filesystem::path(a.out) / "manifest.json", ec))
      throw lfc::Error(a.out + ": exists and is not a light-field store; refusing to replace it");
  }
  const std::filesystem::path out_path(a.out);
  const std::filesystem::path parent =
      out_path.has_parent_path() ? out_path.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(parent, ec))
    throw lfc::Error(a.out + ": the folder '" + parent.string() + "' does not exist");
}

// --displays: the node's `node_rank`-th rank renders on entry node_rank mod count.
void choose_display(const BuildArgs& a, int node_rank) {
  if (a.displays.empty()) return;
  const std::string& d = a.displays[std::size_t(node_rank) % a.displays.size()];
  ::setenv("DISPLAY", d.c_str(), 1);
}

// Writes the store and prints its shape and the build's times; `ranks` > 1: the VTK
// share is of all ranks' time.
void write_store_and_report(const BuildArgs& a, const lfc::scene::VolumeScene& scene,
                            const lfc::scene::RenderedLightField& built, double build_s,
                            int ranks) {
  const lfc::io::LightFieldMetadata meta = lfc::scene::store_metadata(scene);
  const auto t_write = Clock::now();
  lfc::io::write_light_field_store(a.out, built.lf, built.pages, built.fallback, meta, a.force);
  const double write_s = since(t_write);

  print_shape(built.lf, built.pages.stored_count(), built.pages.empty_count(),
              built.pages.missing_count(), built.fallback.bytes(), scene.volume().grid().unit);
  const auto& pr = built.page_result;
  const auto& fr = built.fallback_result;
  std::printf("build: %.2f s: fallback %.2f s (%" PRIu64 " renders), pages %.2f s (%" PRIu64
              " renders; %.4f s per camera image, %.2f ms per page, %.0f pages/s; VTK %.0f %%",
              build_s, fr.seconds, fr.renders, pr.seconds, pr.renders,
              pr.seconds / std::max(1u, built.lf.image_count()),
              1e3 * pr.seconds / std::max<double>(1.0, double(pr.pages)),
              double(pr.pages) / std::max(1e-9, pr.seconds),
              100.0 * (pr.render_seconds + fr.render_seconds) / std::max(1e-9, build_s * ranks));
  if (ranks > 1) std::printf(" of %d ranks", ranks);
  std::printf(")\n");
  std::printf("wrote %s in %.2f s\n", a.out.c_str(), write_s);
}

// The build's depth layers: --depth-factor (at least 1), --depth-estimate, the quartile
// planes unless --no-depth-quartiles; the cameras over every core.
lfc::DepthRenderOptions depth_options(const BuildArgs& a) {
  DepthArgs d;
  d.factor = std::max(1u, a.depth_factor);
  d.estimate = a.depth_estimate;
  lfc::DepthRenderOptions o = d.options();
  o.quartiles = !a.no_quartiles;
  return o;
}

// The depth layers of a built light field (--depth-factor), stored with it; a scene that
// cannot have them (several channels, MIP) is built without, and says so.
void add_depth_layers(const BuildArgs& a, const lfc::scene::VolumeScene& scene,
                      lfc::scene::RenderedLightField& built) {
  if (a.depth_factor == 0) return;
  std::string why;
  if (!scene.depth_supported(&why)) {
    std::printf("depth layers: none (%s)\n", why.c_str());
    return;
  }
  const auto t0 = Clock::now();
  lfc::DepthField field = lfc::render_depth_field(
      scene.volume(), scene.opacity_table(), built.lf, depth_options(a), [&](std::uint32_t done, std::uint32_t n) {
        if (!a.stack.quiet) std::fprintf(stderr, "\rdepth layers: %u/%u", done, n);
        return !g_interrupted;
      });
  if (!a.stack.quiet) std::fprintf(stderr, "\n");
  if (g_interrupted || !field.complete()) throw lfc::Cancelled();
  lfc::set_depth_ranges(field, built.lf);
  std::printf("depth layers: 1/%u resolution, %s%s, %.2f MB in %.2f s\n", a.depth_factor,
              a.depth_estimate.c_str(), field.planes() > 1 ? " and quartile planes" : "",
              double(field.bytes()) / 1e6, since(t0));
  built.fallback.set_depth(std::move(field));
}

// `lightfield build --target-ssim T`: the camera count fitted to the scene (lightfield fit
// with the build's spec, mapper and depth layers), from --cameras up, the store written for
// the count chosen.
void run_fitted_build(const BuildArgs& a, std::shared_ptr<lfc::scene::VolumeScene> scene,
                      const lfc::LightFieldSpec& spec) {
  lfc::scene::FitOptions o;
  o.target_ssim = a.target_ssim;
  o.first_cameras = a.cameras;
  o.max_cameras = a.max_cameras;
  o.max_slabs = a.max_slabs;
  o.spec = spec;
  o.mapper = lfc::scene::parse_mapper(a.mapper);
  o.render.max_render_side = a.max_render;
  std::string why;
  o.depth = a.depth_factor > 0 && scene->depth_supported(&why);
  if (a.depth_factor > 0 && !o.depth) std::printf("depth layers: none (%s)\n", why.c_str());
  o.depth_options = depth_options(a);
  if (a.max_slabs > a.slabs && !o.depth)
    throw lfc::Error("--max-slabs needs depth layers (each slab has its own)");
  std::printf("fitting: doubling from %u cameras until %d views between cameras reach mean SSIM "
              "%.5g (%s, %s mapper, %d x %d), at most %u cameras",
              a.cameras, o.views, a.target_ssim, o.depth ? "depth-aware" : "focal plane",
              a.mapper.c_str(), spec.viewport_width, spec.viewport_height, a.max_cameras);
  if (a.max_slabs > a.slabs)
    std::printf(", the slabs doubled from %u to at most %u", a.slabs, a.max_slabs);
  std::printf("\n");
  InterruptGuard interrupt;
  const auto t0 = Clock::now();
  lfc::scene::RenderedLightField built;
  const auto steps = lfc::scene::fit_light_field(
      scene, o,
      [&](const lfc::scene::FitStep& s) {
        if (s.skipped) {
          std::printf("  %u cameras, %u slab%s: skipped, predicted mean SSIM %.4f\n", s.cameras,
                      s.slabs, s.slabs == 1 ? "" : "s", s.predicted_ssim);
          return;
        }
        std::printf("  %u cameras, %u slab%s: mean SSIM %.4f (min %.4f, object %.4f), %.2f MB of "
                    "pages, %.1f s%s\n",
                    s.cameras, s.slabs, s.slabs == 1 ? "" : "s", s.mean_ssim, s.min_ssim,
                    s.mean_object, s.stored_bytes / 1e6, s.build_seconds,
                    s.reached ? "  <- target reached" : "");
        std::fflush(stdout);
        if (g_interrupted) throw lfc::Cancelled();
      },
      &built);
  const auto& last = lfc::scene::chosen_step(steps);
  if (!last.reached)
    std::printf("fitting: the caps (%u cameras) came before SSIM %.5g: storing the best tried, "
                "%u cameras, %u slab%s (%.4f)\n",
                a.max_cameras, a.target_ssim, last.cameras, last.slabs,
                last.slabs == 1 ? "" : "s", last.mean_ssim);
  write_store_and_report(a, *scene, built, since(t0), 1);
}

void run_build_here(const BuildArgs& a) {
  const auto mapper = lfc::scene::parse_mapper(a.mapper);
  lfc::LightFieldSpec spec = build_spec(a);
  check_target(a);
  choose_display(a, 0);

  auto scene = load_scene(a.stack);
  spec.content = content_window(*scene, a.whole_box, a.stack.quiet);
  if (a.target_ssim > 0.0) return run_fitted_build(a, scene, spec);
  lfc::LightField lf = lfc::build_light_field(scene->volume().grid(), spec);
  if (!a.stack.quiet)
    std::printf("building %u cameras%s, %u pages of %u x %u with the %s mapper\n",
                lf.camera_count(),
                lf.slab_count() > 1 ? (" of " + std::to_string(lf.slab_count()) + " depth slabs").c_str()
                                    : "",
                lf.layout().page_count(), lf.page_size(), lf.page_size(), a.mapper.c_str());
  lfc::scene::PageRenderOptions opt;
  opt.max_render_side = a.max_render;
  ProgressPrinter printer(a.stack.quiet);
  InterruptGuard interrupt;
  const auto t0 = Clock::now();
  lfc::scene::RenderedLightField built = lfc::scene::render_light_field(
      scene, std::move(lf), mapper, opt,
      [&](lfc::scene::BuildStage s, const lfc::scene::PageRenderProgress& p) {
        return printer(s == lfc::scene::BuildStage::Fallback ? "fallback images" : "pages", p);
      });
  if (!built.complete()) throw lfc::Cancelled();
  add_depth_layers(a, *scene, built);
  const double build_s = since(t0);
  write_store_and_report(a, *scene, built, build_s, 1);
}

#ifdef LFC_HAVE_MPI
// One rank of `mpirun -np N lfcvr lightfield build` (vtklfc/distributed, docs/distributed.md):
// every rank renders its share, rank 0 alone checks the target, writes the store and prints.
void build_on_ranks(const BuildArgs& a, lfc::dist::MpiSession& mpi) {
  const bool root = mpi.rank() == 0;
  const auto mapper = lfc::scene::parse_mapper(a.mapper);
  lfc::LightFieldSpec spec = build_spec(a);
  if (root) check_target(a);
  choose_display(a, mpi.node_rank());
  StackArgs stack = a.stack;
  stack.quiet = a.stack.quiet || !root;
  auto scene = load_scene(stack, [&mpi](const std::string& path, const lfc::io::ReadOptions& o) {
    return lfc::dist::read_stack_on_node(mpi, path, o);
  });
  spec.content = content_window(*scene, a.whole_box, stack.quiet);  // every rank: the same voxels
  lfc::LightField lf = lfc::build_light_field(scene->volume().grid(), spec);
  if (!stack.quiet)
    std::printf("building %u cameras, %u pages of %u x %u with the %s mapper on %d ranks (%d %s)\n",
                lf.camera_count(), lf.layout().page_count(), lf.page_size(), lf.page_size(),
                a.mapper.c_str(), mpi.size(), mpi.node_count(),
                mpi.node_count() == 1 ? "node" : "nodes");
  lfc::scene::PageRenderOptions opt;
  opt.max_render_side = a.max_render;
  ProgressPrinter printer(stack.quiet);
  InterruptGuard interrupt;
  const auto t0 = Clock::now();
  lfc::dist::DistributedBuild d = lfc::dist::render_light_field_mpi(
      mpi, scene, std::move(lf), mapper, opt,
      [&](lfc::scene::BuildStage s, const lfc::scene::PageRenderProgress& p) {
        return printer(s == lfc::scene::BuildStage::Fallback ? "fallback images (rank 0)"
                                                             : "pages (all ranks)",
                       p);
      });
  if (root) {
    // The depth layers on rank 0 (the host marcher uses every core of its node), so the
    // store is the one-process build's byte for byte.
    add_depth_layers(a, *scene, d.built);
    const double build_s = since(t0);
    write_store_and_report(a, *scene, d.built, build_s, mpi.size());
    std::printf(
        "ranks: %d on %d %s; cameras split by estimated texels, largest share %.3f x "
        "the mean; rank 0 waited %.2f s for the others\n",
        mpi.size(), mpi.node_count(), mpi.node_count() == 1 ? "node" : "nodes", d.split.imbalance(),
        d.wait_seconds);
    for (std::size_t r = 0; r < d.ranks.size(); ++r) {
      const lfc::dist::RankReport& rr = d.ranks[r];
      std::printf("rank %zu (%s): %u cameras, %.2f Mtexels estimated, %" PRIu64 " pages in %" PRIu64
                  " renders, VTK %.2f s of %.2f s, peak RSS %s (%s shared)\n",
                  r, rr.host.c_str(), rr.cameras, 1e-6 * double(rr.cost), rr.pages.pages,
                  rr.pages.renders + rr.fallback.renders,
                  rr.pages.render_seconds + rr.fallback.render_seconds, rr.seconds,
                  mib(double(rr.peak_rss)).c_str(), mib(double(rr.shared_rss)).c_str());
    }
    std::printf(
        "memory: the stack (%s) once per node in shared memory; rank 0 holds the light "
        "field (%s of pages, %s fallback) for the store\n",
        mib(double(scene->volume().bytes())).c_str(),
        mib(double(d.built.pages.stored_bytes())).c_str(),
        mib(double(d.built.fallback.bytes())).c_str());
    std::fflush(stdout);
  }
  // Every rank waits for the store: a rank that ends first would look like success.
  lfc::dist::check_mpi(MPI_Barrier(mpi.world()), "waiting for rank 0 to write the store");
}
#endif

void run_build(const BuildArgs& a) {
#ifdef LFC_HAVE_MPI
  if (lfc::dist::launched_by_mpi()) {
    lfc::dist::MpiSession mpi;
    if (mpi.size() == 1) return run_build_here(a);  // -np 1: the one-process build
    if (a.target_ssim > 0.0)
      throw lfc::Error("--target-ssim builds in one process (each step is scored before the "
                       "next is sized): run it without mpirun");
    try {
      build_on_ranks(a, mpi);
    } catch (const lfc::Cancelled&) {
      mpi.abort_job("cancelled", 130);
    } catch (const std::exception& e) {
      mpi.abort_job(e.what(), 1);
    }
    return;
  }
#else
  if (lfc::dist::launched_world_size() > 1)
    throw lfc::Error(
        "this lfcvr was built without MPI (LFC_WITH_MPI): under mpirun every rank "
        "would build the whole light field; run it once, or rebuild with "
        "libopenmpi-dev installed");
#endif
  run_build_here(a);
}

void add_build(CLI::App& lf_cmd) {
  auto a = std::make_shared<BuildArgs>();
  auto* cmd = lf_cmd.add_subcommand(
      "build", "Render a light field of a z-stack through VTK and write a light-field store");
  add_stack_options(cmd, a->stack);
  cmd->add_option("--cameras,-n", a->cameras,
                  "number of cameras (two-plane: rounded to a square grid)")
      ->check(CLI::Range(1u, 1000000u))
      ->capture_default_str();
  cmd->add_option("--parameterization", a->parameterization, "spherical or two-plane")
      ->check(CLI::IsMember({"spherical", "two-plane"}))
      ->capture_default_str();
  cmd->add_option("--page", a->page, "page size P in texels (default: from the image size)")
      ->check(CLI::Range(1u, 4096u));
  cmd->add_option("--size", a->size,
                  "viewport WxH the resolution is chosen for (the light field samples the "
                  "default view's pixel footprint, never finer than the voxels)")
      ->check(size_validator())
      ->capture_default_str();
  cmd->add_option("--mapper", a->mapper, "VTK ray caster: gpu or cpu (fixed point)")
      ->check(CLI::IsMember({"gpu", "cpu"}))
      ->capture_default_str();
  cmd->add_option("--fallback-factor", a->fallback_factor,
                  "fallback texel = texel x factor (1 to 256)")
      ->check(CLI::Range(1u, 256u))
      ->capture_default_str();
  cmd->add_option("--distance", a->distance,
                  "default view distance in bounding radii: the sphere U's radius or the "
                  "camera plane's distance (at least 1.05)")
      ->check(CLI::Range(1.05, 1000.0))
      ->capture_default_str();
  cmd->add_option("--fov", a->fov, "default view field of view, degrees (sets the resolution)")
      ->check(CLI::Range(0.1, 170.0))
      ->capture_default_str();
  cmd->add_option("--max-render", a->max_render,
                  "largest side of one VTK render, texels (larger images are tiled)")
      ->check(CLI::Range(1, lfc::scene::kMaxRenderSize))
      ->capture_default_str();
  cmd->add_option("--out,-o", a->out, "output folder (the light-field store)")->required();
  cmd->add_flag("--force", a->force, "replace an existing light-field store at --out");
  add_depth_factor_option(cmd, a->depth_factor,
                          "depth layers at 1/N resolution, stored with the light field (0: none)",
                          0u);
  add_depth_estimate_option(cmd, a->depth_estimate);
  add_whole_box_flag(cmd, a->whole_box);
  add_no_depth_quartiles_flag(cmd, a->no_quartiles);
  add_slabs_option(cmd, a->slabs,
                   "depth slabs per camera (1 to 8): each camera also imaged as N slabs with "
                   "their own depth layers, composited per pixel (a multi-plane image; thick "
                   "translucent stacks between cameras)");
  cmd->add_option("--target-ssim", a->target_ssim,
                  "fit the camera count to the scene: double from --cameras until views between "
                  "cameras reach this mean SSIM against full resolution (0: --cameras as given)")
      ->check(CLI::Range(0.0, 0.99999));
  cmd->add_option("--max-cameras", a->max_cameras, "the cap of --target-ssim")
      ->check(CLI::Range(3u, 1000000u))
      ->capture_default_str();
  add_max_slabs_option(cmd, a->max_slabs,
                       "with --target-ssim: also fit the slab count, doubling from --slabs to at "
                       "most N, the smallest light field that reaches the target chosen "
                       "(default: --slabs throughout)");
  cmd->add_option("--displays", a->displays,
                  "X displays for the ranks of a node, e.g. :0.0,:0.1 (one X screen per GPU): "
                  "the node's i-th rank renders on entry i mod count (default: $DISPLAY)")
      ->delimiter(',');
  cmd->callback([a] { run_build(*a); });
}

// ------------------------------------------------------------------ info

struct InfoArgs {
  std::string lf;
};

std::uint64_t file_bytes(const std::string& dir, const char* name) {
  std::error_code ec;
  const auto n = std::filesystem::file_size(std::filesystem::path(dir) / name, ec);
  return ec ? 0 : std::uint64_t(n);
}

void run_info(const InfoArgs& a) {
  const auto t0 = Clock::now();
  const lfc::io::StoredLightField d = lfc::io::read_light_field_store(a.lf);
  std::printf("store %s: format version %d, read and verified in %.2f s\n", a.lf.c_str(),
              lfc::io::kLightFieldStoreVersion, since(t0));
  const lfc::Box& b = d.light_field.bounds();
  std::printf("volume bounds (%g, %g, %g) - (%g, %g, %g)\n", b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y,
              b.hi.z);
  print_shape(d.light_field, d.pages.stored_count(), d.pages.empty_count(), d.pages.missing_count(),
              d.fallback.bytes(), "units");
  std::printf("files: pages.bin %s, fallback.bin %s, manifest.json %s; fallback %s\n",
              mib(double(file_bytes(a.lf, "pages.bin"))).c_str(),
              mib(double(file_bytes(a.lf, "fallback.bin"))).c_str(),
              mib(double(file_bytes(a.lf, "manifest.json"))).c_str(),
              d.fallback.complete() ? "complete" : "INCOMPLETE");
  std::printf("transfer function: %s (hash %s)\n", d.metadata.transfer_function_id.c_str(),
              d.metadata.transfer_function_hash.c_str());
}

void add_info(CLI::App& lf_cmd) {
  auto a = std::make_shared<InfoArgs>();
  auto* cmd =
      lf_cmd.add_subcommand("info", "Print the shape of a light-field store (read and verified)");
  cmd->add_option("--lf", a->lf, "light-field store folder")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->callback([a] { run_info(*a); });
}

// ------------------------------------------------------------------ render

struct RenderArgs {
  std::string lf;
  lfc::ViewParams view;
  std::string size = "1280x720";
  std::string resident = "all";
  std::uint32_t seed = 1;
  std::string background = "0,0,0";
  std::string out, sources_map, missing_map;
  int threads = 0;
  int repeat = 1;
};

void run_render(const RenderArgs& a) {
  int w = 0, h = 0;
  parse_size(a.size, w, h);
  double fraction = 1.0;
  parse_resident(a.resident, fraction);
  glm::vec3 bg;
  parse_rgb(a.background, bg);
  const auto t_read = Clock::now();
  const lfc::io::StoredLightField d = lfc::io::read_light_field_store(a.lf);
  const double read_s = since(t_read);
  const lfc::LightField& lf = d.light_field;
  ServableViews servable(lf);
  servable.check(a.view, "the view from " + a.lf);
  servable.print_warnings();
  if (!d.fallback.complete())
    std::fprintf(stderr, "lfcvr: warning: %s: the fallback light field is incomplete\n",
                 a.lf.c_str());
  const std::vector<std::int32_t> table = lfc::scene::resident_subset(d.pages, fraction, a.seed);
  const lfc::PageTableView view{table.data(), d.pages.slot_data().data(), lf.page_size()};
  lfc::CpuRenderOptions cpu;
  cpu.threads = a.threads;
  lfc::LightFieldFrame frame;
  std::vector<double> times;
  for (int i = 0; i < a.repeat; ++i) {
    const auto t0 = Clock::now();
    lfc::render_view_cpu(lf, a.view, w, h, view, d.fallback.view(), frame, 16, cpu);
    times.push_back(since(t0));
  }
  lfc::io::write_png(a.out, lfc::scene::over_background(frame.colour, bg.x, bg.y, bg.z));
  if (!a.sources_map.empty()) lfc::io::write_png(a.sources_map, lfc::scene::sources_map(frame));
  if (!a.missing_map.empty()) lfc::io::write_png(a.missing_map, lfc::scene::missing_map(frame));

  std::uint64_t resident = 0;
  for (std::int32_t e : table) resident += e >= 0;
  std::printf("store %s read in %.2f s: %u cameras, %" PRIu64
              " of %u stored pages resident (%s, seed %u)\n",
              a.lf.c_str(), read_s, lf.camera_count(), resident, d.pages.stored_count(),
              a.resident.c_str(), a.seed);
  std::printf(
      "view: azimuth %g, elevation %g, distance %g, fov %g, focus %g, aperture %g spacings "
      "(r = %.4g)\n",
      a.view.azimuth_deg, a.view.elevation_deg, a.view.distance, a.view.fov_deg, a.view.focus,
      a.view.aperture, lf.aperture_radius(a.view.aperture));
  if (d.fallback.depth().empty())
    std::printf("sampling: the focal plane (the store has no depth layers)\n");
  else
    std::printf("sampling: depth-aware (depth layers at 1/%u resolution)\n",
                d.fallback.depth().factor());
  std::printf("rendered %d x %d on the CPU in %.3f s", w, h, times[0]);
  if (times.size() > 1) std::printf(" (median of %zu: %.3f s)", times.size(), median(times));
  std::printf("; missing ray contribution %.2f %%\n", 100.0 * frame.missing_fraction());
  std::printf("wrote %s", a.out.c_str());
  if (!a.sources_map.empty())
    std::printf(", %s (grey full light field, blue fallback)", a.sources_map.c_str());
  if (!a.missing_map.empty()) std::printf(", %s (white = all rays missing)", a.missing_map.c_str());
  std::printf("\n");
}

void add_render(CLI::App& lf_cmd) {
  auto a = std::make_shared<RenderArgs>();
  auto* cmd = lf_cmd.add_subcommand(
      "render", "Render a view from a light-field store on the CPU (no display needed)");
  cmd->add_option("--lf", a->lf, "light-field store folder")
      ->required()
      ->check(CLI::ExistingDirectory);
  add_view_options(cmd, a->view);
  cmd->add_option("--distance", a->view.distance, "view: eye to centre, bounding radii")
      ->check(CLI::Range(0.01, 1000.0))
      ->capture_default_str();
  cmd->add_option("--aperture", a->view.aperture,
                  "aperture radius in mean camera spacings (0: nearest camera; full is 3)")
      ->check(CLI::Range(0.0, lfc::kFullAperture))
      ->capture_default_str();
  cmd->add_option("--focus", a->view.focus,
                  "focal plane offset from the centre towards the eye, bounding radii (below "
                  "the distance; between -1 and 1 it cuts the volume)")
      ->check(CLI::Range(-1000.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--size", a->size, "image size WxH")
      ->check(size_validator())
      ->capture_default_str();
  cmd->add_option("--resident", a->resident,
                  "non-empty full-resolution pages resident: all, none or a random FRACTION of "
                  "them (EMPTY pages need no slot and always count as resident)")
      ->check(CLI::Validator(
          [](std::string& s) {
            double f;
            return parse_resident(s, f);
          },
          "all|none|FRACTION"))
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "seed of the random residency")->capture_default_str();
  cmd->add_option("--background", a->background, "background R,G,B (0..1 or 0..255)")
      ->check(CLI::Validator(
          [](std::string& s) {
            glm::vec3 c;
            return parse_rgb(s, c);
          },
          "R,G,B"))
      ->capture_default_str();
  cmd->add_option("--out,-o", a->out, "output PNG")->required()->check(png_validator());
  cmd->add_option("--sources-map", a->sources_map,
                  "PNG of where each pixel came from: grey full light field, blue fallback")
      ->check(png_validator());
  cmd->add_option("--missing-map", a->missing_map,
                  "PNG of the per-pixel missing ray contribution (white = 100 %)")
      ->check(png_validator());
  cmd->add_option("--threads", a->threads, "CPU threads (0: all)")->check(CLI::Range(0, 1024));
  cmd->add_option("--repeat", a->repeat, "render N times, report the median")
      ->check(CLI::Range(1, 1000));
  cmd->callback([a] { run_render(*a); });
}

// ------------------------------------------------------------------ curve

struct CurveArgs {
  StackArgs stack;
  std::vector<std::uint32_t> cameras{12, 48, 192, 768};
  std::string parameterization = "spherical";
  std::string size = "320x320";
  lfc::ViewParams view;
  std::vector<double> apertures{0.0, 1.0, 3.0};
  std::string mapper = "cpu";
  std::string csv, chart, images;
  int threads = 0;
  DepthArgs depth;
  bool whole_box = false;
  double zoom = 1.0;
  std::uint32_t slabs = 0;
};

void run_curve(CurveArgs& a) {
  lfc::scene::CurveOptions o;
  o.parameterization = lfc::parse_parameterization(a.parameterization);
  o.camera_counts = a.cameras;
  parse_size(a.size, o.width, o.height);
  o.view = a.view;
  o.view.distance = 3.0;
  o.apertures = a.apertures;
  o.mapper = lfc::scene::parse_mapper(a.mapper);
  o.threads = a.threads;
  o.keep_images = !a.images.empty();
  o.depth = a.depth.on;
  o.depth_options = a.depth.options(a.threads);
  o.zoom = a.zoom;
  o.slabs = a.slabs;
  if (o.slabs >= 2 && !o.depth)
    throw lfc::Error("--slabs needs --depth (each slab has its own depth layer)");
  if (!a.images.empty() && !std::filesystem::is_directory(a.images))
    throw lfc::Error(a.images + ": no such folder");
  auto scene = load_scene(a.stack);
  std::string why;
  if (o.depth && !scene->depth_supported(&why)) throw lfc::Error(a.stack.stack + ": " + why);
  o.content = content_window(*scene, a.whole_box, a.stack.quiet);
  // Every camera count and aperture checked before the first (long) build; the view's eye
  // is moved between cameras on U, which changes nothing the check looks at.
  for (std::uint32_t n : a.cameras) {
    lfc::LightFieldSpec spec;
    spec.parameterization = o.parameterization;
    spec.camera_count = n;
    spec.viewport_width = o.width;
    spec.viewport_height = o.height;
    spec.default_view = o.view;
    const lfc::LightField geometry = lfc::build_light_field(scene->volume().grid(), spec);
    ServableViews servable(geometry);
    for (double ap : a.apertures) {
      lfc::ViewParams v = o.view;
      v.aperture = ap;
      char where[64];
      std::snprintf(where, sizeof where, "%u cameras, aperture %g", n, ap);
      servable.check(v, where);
    }
    servable.print_warnings();
  }
  std::printf("%-8s %-11s %-6s %-9s %-10s %-8s", "cameras", "image", "pages", "stored", "spacing",
              "eye/sp");
  for (double ap : a.apertures) std::printf(" ssim@a=%-4g", ap);
  for (double ap : a.apertures) std::printf(" object@a=%-4g", ap);
  if (o.depth) {
    for (double ap : a.apertures) std::printf(" depth@a=%-4g", ap);
    for (double ap : a.apertures) std::printf(" dobject@a=%-4g", ap);
  }
  std::printf(" preview2 pobject2 build_s%s\n", o.depth ? " depth_s depth_MB" : "");
  InterruptGuard interrupt;
  const auto points = lfc::scene::ssim_curve(scene, o, [&](const lfc::scene::CurvePoint& p) {
    char spacing[32];
    std::snprintf(spacing, sizeof spacing, "%.2f%s",
                  p.mean_spacing_deg > 0 ? p.mean_spacing_deg : p.mean_spacing,
                  p.mean_spacing_deg > 0 ? "deg" : "");
    char image[32];
    std::snprintf(image, sizeof image, "%ux%u", p.typical_width, p.typical_height);
    std::printf("%-8u %-11s %-6" PRIu64 " %-9" PRIu64 " %-10s %-8.3f", p.cameras, image, p.pages,
                p.stored_pages, spacing, p.eye_to_nearest);
    for (double s : p.ssim) std::printf(" %-11.4f", s);
    for (double s : p.object_ssim) std::printf(" %-13.4f", s);
    for (double s : p.depth_ssim) std::printf(" %-12.4f", s);
    for (double s : p.depth_object_ssim) std::printf(" %-14.4f", s);
    std::printf(" %-8.4f %-8.4f %.1f", p.preview_ssim, p.preview_object_ssim, p.build_seconds);
    if (!p.depth_ssim.empty())
      std::printf(" %.2f %.2f  pages tested focal/box/layers %zu/%zu/%zu", p.depth_seconds,
                  p.depth_bytes / 1e6, p.pages_tested_focal, p.pages_tested_box,
                  p.pages_tested_layers);
    std::printf("\n");
    if (!p.slab_ssim.empty()) {
      std::printf("%-8s %u slabs: stored %" PRIu64 ", build %.1f s; frame", "", o.slabs,
                  p.slab_stored_pages, p.slab_build_seconds);
      for (std::size_t i = 0; i < p.slab_ssim.size(); ++i)
        std::printf(" %.4f@a=%g", p.slab_ssim[i], a.apertures[i]);
      std::printf("; object");
      for (std::size_t i = 0; i < p.slab_object_ssim.size(); ++i)
        std::printf(" %.4f@a=%g", p.slab_object_ssim[i], a.apertures[i]);
      std::printf("\n");
    }
    std::fflush(stdout);
    if (g_interrupted) throw lfc::Cancelled();
  });
  const char* par = a.parameterization.c_str();
  if (!a.images.empty()) {
    const std::string dir = a.images + "/";
    lfc::io::write_png(dir + "reference_" + par + ".png",
                       lfc::scene::over_background(points.front().reference, 0, 0, 0));
    for (const auto& p : points)
      for (std::size_t i = 0; i < p.frames.size(); ++i) {
        char name[128];
        std::snprintf(name, sizeof name, "lf_%s_n%u_a%g.png", par, p.cameras, a.apertures[i]);
        lfc::io::write_png(dir + name, lfc::scene::over_background(p.frames[i], 0, 0, 0));
        if (i < p.depth_frames.size()) {
          std::snprintf(name, sizeof name, "lf_depth_%s_n%u_a%g.png", par, p.cameras,
                        a.apertures[i]);
          lfc::io::write_png(dir + name, lfc::scene::over_background(p.depth_frames[i], 0, 0, 0));
        }
        if (i < p.slab_frames.size()) {
          std::snprintf(name, sizeof name, "lf_slabs_%s_n%u_a%g.png", par, p.cameras,
                        a.apertures[i]);
          lfc::io::write_png(dir + name, lfc::scene::over_background(p.slab_frames[i], 0, 0, 0));
        }
      }
  }
  if (!a.csv.empty()) {
    lfc::io::CsvTable t({"parameterization", "cameras", "aperture", "ssim", "ssim_object",
                         "object_share", "image_w", "image_h", "page_size", "pages", "stored_pages",
                         "mean_spacing", "mean_spacing_deg", "eye_to_nearest_spacings", "azimuth",
                         "elevation", "distance", "build_seconds", "render_seconds",
                         "depth_ssim", "depth_ssim_object", "depth_render_seconds",
                         "depth_seconds", "depth_bytes", "preview2_ssim",
                         "preview2_ssim_object", "slabs", "slab_ssim", "slab_ssim_object",
                         "slab_stored_pages", "slab_build_seconds"});
    for (const auto& p : points)
      for (std::size_t i = 0; i < p.ssim.size(); ++i)
        t.row()
            .add(a.parameterization)
            .add(std::uint64_t(p.cameras))
            .add(a.apertures[i])
            .add(p.ssim[i])
            .add(p.object_ssim[i])
            .add(p.object_share[i])
            .add(std::uint64_t(p.typical_width))
            .add(std::uint64_t(p.typical_height))
            .add(std::uint64_t(p.page_size))
            .add(p.pages)
            .add(p.stored_pages)
            .add(p.mean_spacing)
            .add(p.mean_spacing_deg)
            .add(p.eye_to_nearest)
            .add(p.view.azimuth_deg)
            .add(p.view.elevation_deg)
            .add(p.view.distance)
            .add(p.build_seconds)
            .add(p.render_seconds[i])
            .add(i < p.depth_ssim.size() ? p.depth_ssim[i] : 0.0)
            .add(i < p.depth_ssim.size() ? p.depth_object_ssim[i] : 0.0)
            .add(i < p.depth_ssim.size() ? p.depth_render_seconds[i] : 0.0)
            .add(p.depth_seconds)
            .add(p.depth_bytes)
            .add(p.preview_ssim)
            .add(p.preview_object_ssim)
            .add(std::uint64_t(p.slab_ssim.empty() ? 0 : a.slabs))
            .add(i < p.slab_ssim.size() ? p.slab_ssim[i] : 0.0)
            .add(i < p.slab_ssim.size() ? p.slab_object_ssim[i] : 0.0)
            .add(p.slab_stored_pages)
            .add(p.slab_build_seconds);
    t.write(a.csv);
    std::printf("wrote %s\n", a.csv.c_str());
  }
  if (!a.chart.empty()) {
    lfc::io::Chart c;
    c.title = std::string("SSIM vs camera count (") + par + ", " + a.size + ")";
    c.x_label = "cameras";
    c.log_x = true;
    c.y_label = "SSIM vs VTK full resolution (lines: frame, points: object)";
    for (std::size_t i = 0; i < a.apertures.size(); ++i) {
      lfc::io::ChartSeries s;
      char name[64];
      std::snprintf(name, sizeof name, "aperture %g", a.apertures[i]);
      s.name = name;
      s.style = lfc::io::SeriesStyle::LineAndPoints;
      lfc::io::ChartSeries obj;
      obj.name = s.name + ", object";
      obj.style = lfc::io::SeriesStyle::Points;
      obj.color = lfc::io::chart_color(int(i));
      s.color = obj.color;
      for (const auto& p : points) {
        s.x.push_back(double(p.cameras));
        s.y.push_back(p.ssim[i]);
        obj.x.push_back(s.x.back());
        obj.y.push_back(p.object_ssim[i]);
      }
      c.series.push_back(std::move(s));
      c.series.push_back(std::move(obj));
      if (points.front().depth_ssim.empty()) continue;
      lfc::io::ChartSeries ds;
      ds.name = std::string(name) + ", depth-aware";
      ds.style = lfc::io::SeriesStyle::LineAndPoints;
      ds.color = lfc::io::chart_color(int(a.apertures.size() + i));
      for (const auto& p : points) {
        ds.x.push_back(double(p.cameras));
        ds.y.push_back(p.depth_ssim[i]);
      }
      c.series.push_back(std::move(ds));
    }
    lfc::io::write_chart_svg(a.chart, c);
    std::printf("wrote %s\n", a.chart.c_str());
  }
}

void add_curve(CLI::App& lf_cmd) {
  auto a = std::make_shared<CurveArgs>();
  a->view.azimuth_deg = 35.0;
  a->view.elevation_deg = 40.0;
  auto* cmd = lf_cmd.add_subcommand(
      "curve",
      "SSIM of a view between cameras against the VTK rendering, for several camera counts");
  add_stack_options(cmd, a->stack);
  cmd->add_option("--cameras,-n", a->cameras, "camera counts, e.g. 12,48,192,768")
      ->delimiter(',')
      ->check(CLI::Range(3u, 1000000u))
      ->capture_default_str();
  cmd->add_option("--parameterization", a->parameterization, "spherical or two-plane")
      ->check(CLI::IsMember({"spherical", "two-plane"}))
      ->capture_default_str();
  cmd->add_option("--size", a->size, "viewport WxH")
      ->check(size_validator(11))
      ->capture_default_str();
  add_view_options(cmd, a->view);
  cmd->add_option("--apertures", a->apertures, "apertures in mean camera spacings, e.g. 0,1,3")
      ->delimiter(',')
      ->check(CLI::Range(0.0, lfc::kFullAperture))
      ->capture_default_str();
  cmd->add_option("--mapper", a->mapper, "VTK ray caster for pages and reference: gpu or cpu")
      ->check(CLI::IsMember({"gpu", "cpu"}))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "CPU light-field renderer threads (0: all)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--csv", a->csv, "CSV of every point")->check(out_file_validator("FILE.csv"));
  cmd->add_option("--chart", a->chart, "SVG chart of the curve (.svg)")
      ->check(out_file_validator("FILE.svg"));
  cmd->add_option("--images", a->images, "folder for the reference and light-field PNGs");
  add_depth_options(cmd, a->depth,
                    "also render depth layers and each aperture with depth-aware sampling "
                    "(the same pages), beside the focal plane");
  add_whole_box_flag(cmd, a->whole_box);
  cmd->add_option("--slabs", a->slabs,
                  "with --depth: also every camera as N depth slabs (a multi-plane image, up to "
                  "N times the pages), composited front to back")
      ->check(CLI::Range(2u, lfc::kMaxDepthSlabs));
  cmd->add_option("--zoom", a->zoom,
                  "frames zoomed Z times into the view, the light field built for the unzoomed "
                  "view (texels magnified Z times)")
      ->check(CLI::Range(1.0, 64.0))
      ->capture_default_str();
  cmd->add_option("--focus", a->view.focus,
                  "focal plane offset from the centre towards the eye, bounding radii")
      ->check(CLI::Range(-10.0, 10.0))
      ->capture_default_str();
  cmd->callback([a] { run_curve(*a); });
}

// ------------------------------------------------------------------ fit

struct FitArgs {
  StackArgs stack;
  double target = 0.98;
  bool object = false;
  std::uint32_t first = 64, max = 4096;
  int views = 6;
  std::string size = "320x320";
  double aperture = 1.5;
  std::string mapper = "cpu";
  int threads = 0;
  DepthArgs depth;
  bool no_depth = false;
  bool whole_box = false;
  std::uint32_t slabs = 1;
  std::uint32_t max_slabs = lfc::kMaxDepthSlabs;
  std::string csv;
};

void run_fit(FitArgs& a) {
  lfc::scene::FitOptions o;
  o.target_ssim = a.target;
  o.object = a.object;
  o.first_cameras = a.first;
  o.max_cameras = a.max;
  o.views = a.views;
  parse_size(a.size, o.spec.viewport_width, o.spec.viewport_height);
  o.spec.default_view.distance = 3.0;
  o.spec.slabs = a.slabs;
  o.aperture = a.aperture;
  o.mapper = lfc::scene::parse_mapper(a.mapper);
  o.threads = a.threads;
  o.depth = !a.no_depth;
  o.max_slabs = o.depth ? a.max_slabs : a.slabs;  // the focal plane has no slabs to fit
  o.depth_options = a.depth.options(a.threads);
  auto scene = load_scene(a.stack);
  std::string why;
  if (o.depth && !scene->depth_supported(&why)) throw lfc::Error(a.stack.stack + ": " + why);
  o.spec.content = content_window(*scene, a.whole_box, a.stack.quiet);
  const std::string slabs =
      o.max_slabs > a.slabs
          ? ", " + std::to_string(a.slabs) + " to " + std::to_string(o.max_slabs) +
                " depth slabs (smallest predicted size first)"
          : a.slabs > 1 ? ", " + std::to_string(a.slabs) + " depth slabs" : "";
  std::printf("fit: mean %s SSIM >= %.4f over %d views between cameras, aperture %g, %s%s, "
              "%u to %u cameras\n",
              a.object ? "object" : "frame", a.target, a.views, a.aperture,
              o.depth ? "depth-aware" : "focal plane", slabs.c_str(), a.first, a.max);
  std::printf("%-8s %-6s %-9s %-9s %-9s %-9s %-8s %-9s %-10s %-9s %s\n", "cameras", "slabs",
              "ssim", "min", "object", "min_obj", "pages", "stored", "stored_MB", "depth_MB",
              "build_s");
  InterruptGuard interrupt;
  const auto steps = lfc::scene::fit_light_field(scene, o, [&](const lfc::scene::FitStep& s) {
    if (s.skipped) {
      std::printf("%-8u %-6u skipped: predicted SSIM %.4f, short of the target\n", s.cameras,
                  s.slabs, s.predicted_ssim);
      std::fflush(stdout);
      return;
    }
    std::printf("%-8u %-6u %-9.4f %-9.4f %-9.4f %-9.4f %-8" PRIu64 " %-9" PRIu64
                " %-10.2f %-9.2f %.1f%s\n",
                s.cameras, s.slabs, s.mean_ssim, s.min_ssim, s.mean_object, s.min_object, s.pages,
                s.stored_pages, s.stored_bytes / 1e6, s.depth_bytes / 1e6, s.build_seconds,
                s.reached ? "  <- target reached" : "");
    std::fflush(stdout);
    if (g_interrupted) throw lfc::Cancelled();
  });
  const auto& last = lfc::scene::chosen_step(steps);
  std::printf("fit: %s at %u cameras, %u slab%s (mean SSIM %.4f, object %.4f; %.2f MB of "
              "pages)\n",
              last.reached ? "target reached" : "the caps came first; the best tried",
              last.cameras, last.slabs, last.slabs == 1 ? "" : "s", last.mean_ssim,
              last.mean_object, last.stored_bytes / 1e6);
  if (!last.reached && o.depth && o.max_slabs < 8)
    // What lets a thick translucent stack reach a target that cameras alone do not
    // (docs/lightfield.md "Depth slabs in the product").
    std::printf("fit: to go higher, a larger cap (--max-cameras) or, for a thick translucent "
                "stack, more depth slabs (--max-slabs %u): one depth per texel registers one of "
                "the layers a ray crosses\n",
                o.max_slabs < 4 ? 4u : 8u);
  if (!a.csv.empty()) {
    lfc::io::CsvTable t({"cameras", "slabs", "mean_ssim", "min_ssim", "mean_object_ssim",
                         "min_object_ssim", "pages", "stored_pages", "stored_bytes",
                         "depth_bytes", "build_seconds", "reached", "chosen", "skipped",
                         "predicted_ssim"});
    for (const auto& s : steps)
      t.row()
          .add(std::uint64_t(s.cameras))
          .add(std::uint64_t(s.slabs))
          .add(s.mean_ssim)
          .add(s.min_ssim)
          .add(s.mean_object)
          .add(s.min_object)
          .add(s.pages)
          .add(s.stored_pages)
          .add(s.stored_bytes)
          .add(s.depth_bytes)
          .add(s.build_seconds)
          .add(std::uint64_t(s.reached))
          .add(std::uint64_t(s.chosen))
          .add(std::uint64_t(s.skipped))
          .add(s.predicted_ssim);
    t.write(a.csv);
    std::printf("wrote %s\n", a.csv.c_str());
  }
}

void add_fit(CLI::App& lf_cmd) {
  auto a = std::make_shared<FitArgs>();
  auto* cmd = lf_cmd.add_subcommand(
      "fit", "The camera and slab count a stack needs: doubles the cameras and the depth slabs "
             "until views between cameras reach a target SSIM against the VTK rendering (or "
             "the caps)");
  add_stack_options(cmd, a->stack);
  cmd->add_option("--target-ssim", a->target, "mean SSIM to reach (0 to 1)")
      ->check(CLI::Range(0.5, 0.99999))
      ->capture_default_str();
  cmd->add_flag("--object", a->object, "the target is on the object SSIM, not the frame's");
  cmd->add_option("--first", a->first, "first camera count")
      ->check(CLI::Range(12u, 1000000u))
      ->capture_default_str();
  cmd->add_option("--max-cameras", a->max, "the size cap")
      ->check(CLI::Range(12u, 1000000u))
      ->capture_default_str();
  cmd->add_option("--views", a->views, "views between cameras scored per step")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--size", a->size, "viewport WxH")->check(size_validator(11))->capture_default_str();
  cmd->add_option("--aperture", a->aperture, "aperture in mean camera spacings")
      ->check(CLI::Range(0.0, lfc::kFullAperture))
      ->capture_default_str();
  cmd->add_option("--mapper", a->mapper, "VTK ray caster for pages and references")
      ->check(CLI::IsMember({"gpu", "cpu"}))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "CPU threads (0: all)")->check(CLI::Range(0, 1024));
  add_depth_options(cmd, a->depth);  // depth-aware unless --no-depth: no --depth flag
  auto* slabs = add_slabs_option(cmd, a->slabs, "depth slabs per camera of the first step (1 to 8)");
  auto* max_slabs = add_max_slabs_option(
      cmd, a->max_slabs,
      "the most depth slabs a step may have: the slab count doubles from --slabs as the camera "
      "count does, the smallest light field that reaches the target chosen (default 8; --slabs "
      "alone: that many throughout)");
  cmd->add_flag("--no-depth", a->no_depth, "fit the focal-plane light field instead");
  add_whole_box_flag(cmd, a->whole_box);
  cmd->add_option("--csv", a->csv, "CSV of every step")->check(out_file_validator("FILE.csv"));
  cmd->callback([a, slabs, max_slabs] {
    if (a->max < a->first) throw lfc::Error("--max-cameras is below --first");
    if (slabs->count() && !max_slabs->count()) a->max_slabs = a->slabs;
    if (a->max_slabs < a->slabs) throw lfc::Error("--max-slabs is below --slabs");
    run_fit(*a);
  });
}

// ------------------------------------------------------------------ bench

struct BenchArgs {
  StackArgs stack;
  std::uint32_t cameras = 256;
  std::string parameterization = "spherical";
  std::string size = "1280x720";
  std::vector<std::string> build_mappers{"gpu", "cpu"};
  lfc::ViewParams view;
  std::vector<double> apertures{0.0, 1.5, 3.0};
  int repeat = 3;
  int single_pages = 64;
  int threads = 0;
  std::string images;
};

void run_bench(BenchArgs& a) {
  int w = 0, h = 0;
  parse_size(a.size, w, h);
  auto scene = load_scene(a.stack);
  lfc::LightFieldSpec spec;
  spec.parameterization = lfc::parse_parameterization(a.parameterization);
  spec.camera_count = a.cameras;
  spec.viewport_width = w;
  spec.viewport_height = h;
  const lfc::LightField geometry = lfc::build_light_field(scene->volume().grid(), spec);
  {
    ServableViews servable(geometry);
    for (double ap : a.apertures) {
      lfc::ViewParams v = a.view;
      v.aperture = ap;
      char where[32];
      std::snprintf(where, sizeof where, "aperture %g", ap);
      servable.check(v, where);
    }
    servable.print_warnings();
  }
  std::printf("light field: %u cameras, %u pages of %u x %u, texel %.4g (viewport %s)\n",
              geometry.camera_count(), geometry.layout().page_count(), geometry.page_size(),
              geometry.page_size(), geometry.texel_size(), a.size.c_str());
  InterruptGuard interrupt;
  auto cancel = [](lfc::scene::BuildStage, const lfc::scene::PageRenderProgress&) {
    return !g_interrupted;
  };

  // 1. Builds, one per mapper; the last one's texels are used below.
  lfc::scene::RenderedLightField built;
  for (const std::string& m : a.build_mappers) {
    const auto mapper = lfc::scene::parse_mapper(m);
    const auto t0 = Clock::now();
    built = lfc::scene::render_light_field(scene, geometry, mapper, {}, cancel);
    const double total = since(t0);
    if (!built.complete()) throw lfc::Cancelled();
    const auto& pr = built.page_result;
    const auto& fr = built.fallback_result;
    std::printf(
        "build (%s mapper): total %.2f s = fallback %.2f s (%u images, %.2f ms each) + "
        "pages %.2f s (%" PRIu64
        " renders, %.4f s per camera image, %.3f ms per page of "
        "%" PRIu64 ", %" PRIu64 " non-empty)\n",
        m.c_str(), total, fr.seconds, geometry.camera_count(),
        1e3 * fr.seconds / geometry.camera_count(), pr.seconds, pr.renders,
        pr.seconds / geometry.camera_count(), 1e3 * pr.seconds / double(pr.pages), pr.pages,
        pr.stored);
    // Pages one at a time (the idle-time filler's worst case): random non-empty pages of
    // different cameras, each rendered alone.
    if (a.single_pages > 0) {
      std::vector<lfc::PageIndex> stored;
      for (lfc::PageIndex p = 0; p < geometry.layout().page_count(); ++p)
        if (built.pages.state(p) == lfc::PageState::Stored) stored.push_back(p);
      std::mt19937 rng(7);
      std::shuffle(stored.begin(), stored.end(), rng);
      std::vector<lfc::PageIndex> pick;
      for (lfc::PageIndex p : stored) {
        if (int(pick.size()) >= a.single_pages) break;
        const std::uint32_t k = geometry.layout().camera_of(p);
        if (!pick.empty() && geometry.layout().camera_of(pick.back()) == k) continue;
        pick.push_back(p);
      }
      lfc::PageStore scratch(geometry.layout());
      lfc::scene::PageRenderer pr1(scene, geometry, mapper);
      if (!pick.empty()) pr1.render_pages({pick.front()}, scratch);  // warm-up: window, upload
      const auto r = pr1.render_pages(pick, scratch);
      std::printf("  single pages (%s mapper): %" PRIu64
                  " pages rendered alone, %.2f ms per page "
                  "(%.0f pages/s)\n",
                  m.c_str(), r.pages, 1e3 * r.seconds / std::max<double>(1.0, double(r.pages)),
                  double(r.pages) / std::max(1e-9, r.seconds));
    }
  }
  if (a.build_mappers.empty())
    built = lfc::scene::render_light_field(scene, geometry, lfc::scene::MapperKind::Gpu);

  // 2. Light-field frames on the CPU at each aperture, and 3. VTK frames of the same view.
  std::printf("frame %d x %d, view azimuth %g, elevation %g, distance %g, fov %g\n", w, h,
              a.view.azimuth_deg, a.view.elevation_deg, a.view.distance, a.view.fov_deg);
  const lfc::PinholeCamera pin = lfc::make_pinhole(a.view, scene->bounds(), w, h);
  std::vector<std::pair<std::string, lfc::ImageRGBA8>> vtk_frames;
  for (const char* m : {"gpu", "cpu"}) {
    lfc::scene::OffscreenRenderer r(scene, lfc::scene::parse_mapper(m));
    r.render(pin);  // warm-up: volume upload, shader compilation
    std::vector<double> t;
    lfc::ImageRGBA8 img;
    for (int i = 0; i < a.repeat; ++i) {
      img = r.render(pin);
      t.push_back(r.last_render_seconds());
    }
    std::printf("  VTK full resolution (%s mapper): %.3f s (median of %d warm frames)\n", m,
                median(t), a.repeat);
    vtk_frames.emplace_back(m, std::move(img));
  }
  lfc::CpuRenderOptions cpu;
  cpu.threads = a.threads;
  for (double ap : a.apertures) {
    lfc::ViewParams v = a.view;
    v.aperture = ap;
    lfc::LightFieldFrame frame;
    std::vector<double> t;
    for (int i = 0; i < a.repeat; ++i) {
      const auto t0 = Clock::now();
      lfc::render_view_cpu(built.lf, v, w, h, built.pages.table_view(), built.fallback.view(),
                           frame, 16, cpu);
      t.push_back(since(t0));
    }
    std::printf("  light field on the CPU, aperture %g: %.3f s (median of %d)", ap, median(t),
                a.repeat);
    for (const auto& [m, img] : vtk_frames) {
      const lfc::SsimResult s = lfc::ssim(frame.colour, img, glm::vec3(0.f));
      std::printf("; SSIM vs %s %.4f (object %.4f over %.1f %% of the frame)", m.c_str(), s.mean,
                  s.object_mean, 100.0 * double(s.object_pixels) / double(s.interior_pixels));
    }
    std::printf("\n");
    if (!a.images.empty()) {
      char name[128];
      std::snprintf(name, sizeof name, "/bench_lf_a%g.png", ap);
      lfc::io::write_png(a.images + name, lfc::scene::over_background(frame.colour, 0, 0, 0));
    }
  }
  if (!a.images.empty())
    for (const auto& [m, img] : vtk_frames)
      lfc::io::write_png(a.images + "/bench_vtk_" + m + ".png",
                         lfc::scene::over_background(img, 0, 0, 0));
  std::printf("CPU threads: %u hardware\n", std::thread::hardware_concurrency());
}

void add_bench(CLI::App& lf_cmd) {
  auto a = std::make_shared<BenchArgs>();
  auto* cmd = lf_cmd.add_subcommand(
      "bench",
      "Time a light-field build and CPU light-field frames against VTK frames, in one run");
  add_stack_options(cmd, a->stack);
  cmd->add_option("--cameras,-n", a->cameras, "number of cameras")
      ->check(CLI::Range(1u, 1000000u))
      ->capture_default_str();
  cmd->add_option("--parameterization", a->parameterization, "spherical or two-plane")
      ->check(CLI::IsMember({"spherical", "two-plane"}))
      ->capture_default_str();
  cmd->add_option("--size", a->size, "viewport WxH (resolution choice and frames)")
      ->check(size_validator(11))
      ->capture_default_str();
  cmd->add_option("--build-mappers", a->build_mappers, "mappers to build with, e.g. gpu,cpu")
      ->delimiter(',')
      ->check(CLI::IsMember({"gpu", "cpu"}))
      ->capture_default_str();
  add_view_options(cmd, a->view);
  cmd->add_option("--distance", a->view.distance, "view: eye to centre, bounding radii")
      ->check(CLI::Range(0.01, 1000.0))
      ->capture_default_str();
  cmd->add_option("--apertures", a->apertures, "apertures in mean camera spacings")
      ->delimiter(',')
      ->check(CLI::Range(0.0, lfc::kFullAperture))
      ->capture_default_str();
  cmd->add_option("--repeat", a->repeat, "timed frames per measurement")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--single-pages", a->single_pages, "pages rendered one at a time (0: skip)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "CPU light-field renderer threads (0: all)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--images", a->images, "folder for the frames as PNGs")
      ->check(CLI::ExistingDirectory);
  cmd->callback([a] { run_bench(*a); });
}

}  // namespace

void add_lightfield_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "lightfield", "Light fields: build (through VTK), info, render (CPU), curve, fit, bench");
  cmd->require_subcommand(1);
  add_build(*cmd);
  add_info(*cmd);
  add_render(*cmd);
  add_curve(*cmd);
  add_fit(*cmd);
  add_bench(*cmd);
}
LFCVR_COMMAND(add_lightfield_command);

}  // namespace lfcvr
