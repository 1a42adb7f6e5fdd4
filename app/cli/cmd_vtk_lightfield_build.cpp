// `lfcvr lightfield build`: renders every page and the fallback light field through VTK and
// writes a light-field store (vtklfc/io/lightfield_store.h) atomically; with --target-ssim
// the fitted light field; under mpirun the cameras are split over the ranks
// (vtklfc/distributed, docs/distributed.md). Needs an X display (VTK renders through X).
#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/cli/depth_option.h"
#include "app/cli/lightfield_commands.h"
#include "app/cli/vtk_cli_common.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/view.h"
#include "vtklfc/distributed/launch.h"
#include "vtklfc/io/lightfield_store.h"
#include "vtklfc/io/zstack_reader.h"
#include "vtklfc/vtk/lightfield_build.h"
#include "vtklfc/vtk/lightfield_fit.h"
#include "vtklfc/vtk/offscreen_renderer.h"
#include "vtklfc/vtk/page_renderer.h"
#include "vtklfc/vtk/scene_store.h"
#ifdef LFC_HAVE_MPI
#include "vtklfc/distributed/distributed_build.h"
#include "vtklfc/distributed/node_volume.h"
#endif

namespace lfcvr::lightfield_cmd {

namespace {

using namespace vtkcli;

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
  lfc::DepthField field =
      lfc::render_depth_field(scene.volume(), scene.opacity_table(), built.lf, depth_options(a),
                              [&](std::uint32_t done, std::uint32_t n) {
                                if (!a.stack.quiet)
                                  std::fprintf(stderr, "\rdepth layers: %u/%u", done, n);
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
  std::printf(
      "fitting: doubling from %u cameras until %d views between cameras reach mean SSIM "
      "%.5g (%s, %s mapper, %d x %d), at most %u cameras",
      a.cameras, o.views, a.target_ssim, o.depth ? "depth-aware" : "focal plane", a.mapper.c_str(),
      spec.viewport_width, spec.viewport_height, a.max_cameras);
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
        std::printf(
            "  %u cameras, %u slab%s: mean SSIM %.4f (min %.4f, object %.4f), %.2f MB of "
            "pages, %.1f s%s\n",
            s.cameras, s.slabs, s.slabs == 1 ? "" : "s", s.mean_ssim, s.min_ssim, s.mean_object,
            s.stored_bytes / 1e6, s.build_seconds, s.reached ? "  <- target reached" : "");
        std::fflush(stdout);
        if (g_interrupted) throw lfc::Cancelled();
      },
      &built);
  const auto& last = lfc::scene::chosen_step(steps);
  if (!last.reached)
    std::printf(
        "fitting: the caps (%u cameras) came before SSIM %.5g: storing the best tried, "
        "%u cameras, %u slab%s (%.4f)\n",
        a.max_cameras, a.target_ssim, last.cameras, last.slabs, last.slabs == 1 ? "" : "s",
        last.mean_ssim);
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
    std::printf(
        "building %u cameras%s, %u pages of %u x %u with the %s mapper\n", lf.camera_count(),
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
      throw lfc::Error(
          "--target-ssim builds in one process (each step is scored before the "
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

}  // namespace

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

}  // namespace lfcvr::lightfield_cmd
