// The strategy registry: names, one-line descriptions and factories, in the order the
// benchmark and the help text list them.
#include <sstream>

#include "vtklfc/core/cache/strategies.h"
#include "vtklfc/core/error.h"

namespace lfc {

namespace {

struct Entry {
  const char* name;
  const char* description;
  std::unique_ptr<CacheStrategy> (*make)(const StrategySettings&);
};

const Entry kEntries[] = {
    {"on-demand", "re-upload every required page every frame (heaviest ray weight first), no reuse",
     [](const StrategySettings&) -> std::unique_ptr<CacheStrategy> {
       return std::make_unique<OnDemandStrategy>();
     }},
    {"lru",
     "load missing required pages (heaviest ray weight first), evict the least recently used",
     [](const StrategySettings&) -> std::unique_ptr<CacheStrategy> {
       return std::make_unique<LruStrategy>();
     }},
    {"lru-index", "lru loading its misses in page-index order (the first lru)",
     [](const StrategySettings&) -> std::unique_ptr<CacheStrategy> {
       return std::make_unique<LruStrategy>(LoadOrder::PageOrder, "lru-index");
     }},
    {"perspective-dr", "dead reckoning only, whole camera images ranked by probability ([BEA*08])",
     [](const StrategySettings& s) -> std::unique_ptr<CacheStrategy> {
       ProbabilitySettings p = s.probability;
       p.future_frames = s.perspective_future_frames;
       p.neighbour_steps = 0;
       p.plan_ahead = false;  // whole images on the critical path, as [BEA*08] describes
       p.keep_seen_frames = 0;  // whole images evicted as [BEA*08] does (the rule is per page)
       return std::make_unique<ProbabilityStrategy>(p, ProbabilityStrategy::Unit::Camera,
                                                    "perspective-dr");
     }},
    {"probability", "dead reckoning + parameter neighbourhoods, page probabilities (sec. 3.2.2)",
     [](const StrategySettings& s) -> std::unique_ptr<CacheStrategy> {
       return std::make_unique<ProbabilityStrategy>(s.probability);
     }},
    {"on-demand-index", "on-demand uploading in page-index order (the first on-demand)",
     [](const StrategySettings&) -> std::unique_ptr<CacheStrategy> {
       return std::make_unique<OnDemandStrategy>(LoadOrder::PageOrder, "on-demand-index");
     }},
};

}  // namespace

const std::vector<std::string>& strategy_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const Entry& e : kEntries) n.emplace_back(e.name);
    return n;
  }();
  return names;
}

std::string strategy_help() {
  std::ostringstream s;
  for (const Entry& e : kEntries) s << e.name << ": " << e.description << "\n";
  return s.str();
}

std::unique_ptr<CacheStrategy> make_strategy(const std::string& name,
                                             const StrategySettings& settings) {
  for (const Entry& e : kEntries)
    if (name == e.name) return e.make(settings);
  std::string known;
  for (const Entry& e : kEntries) known += std::string(known.empty() ? "" : ", ") + e.name;
  throw Error("unknown caching strategy '" + name + "' (known: " + known + ")");
}

}  // namespace lfc
