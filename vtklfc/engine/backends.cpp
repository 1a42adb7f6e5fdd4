// Choosing the light-field backend by name (engine.h make_backend).
#include "vtklfc/core/error.h"
#include "vtklfc/engine/engine.h"

#if LFC_ENGINE_HAVE_CUDA
#include "cuda/engine/lf_backend.cuh"
#endif

namespace lfc::engine {

std::vector<std::string> backend_names() {
#if LFC_ENGINE_HAVE_CUDA
  return {"cpu", "cuda"};
#else
  return {"cpu"};
#endif
}

std::unique_ptr<LightFieldBackend> make_backend(const std::string& name, const LightField& lf,
                                                const FallbackLightField& fallback,
                                                const EngineSettings& settings,
                                                std::string* note) {
  if (name != "auto" && name != "cpu" && name != "cuda")
    throw Error("light-field backend must be auto, cpu or cuda, got '" + name + "'");
  std::string why = "asked for";
  // The CUDA renderer's depth slabs have GPU tests against the CPU (tests/cuda) that have
  // not yet run on a GPU: "auto" keeps slab light fields on the CPU until they have
  // (docs/benchmarks.md); "cuda" uses them.
  const bool unverified_slabs = name == "auto" && lf.slab_count() > 1;
  if (unverified_slabs)
    why = "the CUDA renderer's depth slabs are not yet verified on a GPU (--backend cuda uses "
          "them)";
  if (name != "cpu" && !unverified_slabs) {
#if LFC_ENGINE_HAVE_CUDA
    std::unique_ptr<LightFieldBackend> cuda =
        lfc::cuda::make_engine_backend(lf, fallback, settings.render_tile, why);
    if (cuda) return cuda;
#else
    why = "this lfcvr is built without CUDA";
#endif
    if (name == "cuda") throw Error("light-field backend cuda: " + why);
  }
  if (note) *note = name == "cpu" ? "" : why;
  return make_cpu_backend(lf, fallback, settings.threads, settings.render_tile);
}

}  // namespace lfc::engine
