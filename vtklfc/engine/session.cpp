#include "vtklfc/engine/session.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "vtklfc/core/compositor/compositor_cpu.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/core/stats.h"

namespace lfc::engine {

namespace {
using Clock = std::chrono::steady_clock;

bool parse_number(const std::string& text, std::size_t suffix, double& v) {
  const std::string num = text.substr(0, text.size() - suffix);
  if (num.empty()) return false;
  char* end = nullptr;
  v = std::strtod(num.c_str(), &end);
  return end && *end == '\0' && std::isfinite(v) && v >= 0.0 &&
         num.find_first_of("xXpP") == std::string::npos;
}
bool ends_with(const std::string& s, const std::string& t) {
  return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
}


}  // namespace

ImageRGBA8 source_view(const ImageGray8& sources) {
  ImageRGBA8 out(sources.width, sources.height);
  for (std::size_t i = 0; i < sources.pixels.size(); ++i)
    source_colour(CompositorSource(sources.pixels[i]), &out.pixels[4 * i]);
  return out;
}

IdleBudget IdleBudget::parse(const std::string& text) {
  IdleBudget b;
  double v = 0.0;
  if (ends_with(text, "%") && parse_number(text, 1, v) && v <= 100.0) {
    b.unit = Unit::Share;
    b.amount = v / 100.0;
  } else if (ends_with(text, "ms") && parse_number(text, 2, v)) {
    b.unit = Unit::Milliseconds;
    b.amount = v;
  } else if (ends_with(text, "pages") && parse_number(text, 5, v)) {
    b.unit = Unit::Pages;
    b.amount = v;
  } else {
    throw Error("idle budget: expected a share of the frame interval such as 50%, wall-clock "
                "milliseconds such as 8ms, or pages per frame such as 32pages; got '" +
                text + "'");
  }
  return b;
}

std::string IdleBudget::to_string() const {
  char buf[64];
  switch (unit) {
    case Unit::Share:
      std::snprintf(buf, sizeof buf, "%g%%", 100.0 * amount);
      break;
    case Unit::Milliseconds:
      std::snprintf(buf, sizeof buf, "%gms", amount);
      break;
    case Unit::Pages:
      std::snprintf(buf, sizeof buf, "%gpages", amount);
      break;
  }
  return buf;
}

SessionResult run_session(Engine& engine, VolumeRenderer& renderer, const Trace& trace,
                          const SessionSettings& settings) {
  validate_trace(trace);
  const EngineSettings& es = engine.settings();
  const double interval_s = 1.0 / es.frame_rate;
  SessionResult out;

  // The idle clock: pages on a model clock (a page of texels per unit), a modelled
  // millisecond rate, or the wall clock.
  std::unique_ptr<WorkClock> clock;
  const double page_texels = double(engine.light_field().page_size()) * engine.light_field().page_size();
  double units_per_interval = 0.0;  // idle clock units per frame interval
  if (settings.idle.unit == IdleBudget::Unit::Pages) {
    clock = std::make_unique<ModelClock>(page_texels, 0.0);
    units_per_interval = settings.idle.amount;
    out.clock = "model: one unit per page of texels, " + settings.idle.to_string() + " per frame";
  } else {
    const double ms = settings.idle.unit == IdleBudget::Unit::Share
                          ? settings.idle.amount * 1e3 * interval_s
                          : settings.idle.amount;
    units_per_interval = ms;
    if (settings.model_texels_per_ms > 0.0) {
      clock = std::make_unique<ModelClock>(settings.model_texels_per_ms, 0.0);
      out.clock = "model: " + std::to_string(settings.model_texels_per_ms) + " texels per ms";
    } else {
      clock = std::make_unique<WallClock>();
      out.clock = "wall";
    }
  }

  const bool keep = settings.keep_images;
  // Composed frames are kept for scoring after the loop; previews only where rendered.
  std::vector<ImageRGBA8> composed, previews;
  std::vector<std::uint8_t> has_preview;
  for (std::size_t i = 0; i < trace.frames.size(); ++i) {
    const TraceFrame& tf = trace.frames[i];
    SessionFrame sf;
    sf.frame = engine.frame(tf.view, tf.time_s);
    if (settings.score || keep) {
      composed.push_back(engine.composed().colour);
      const bool p = sf.frame.preview_rendered;
      has_preview.push_back(p ? 1 : 0);
      previews.push_back(p ? engine.last_preview() : ImageRGBA8());
    }
    if (keep) out.sources.push_back(source_view(engine.composed().sources));

    // Idle until the next frame: a share of the interval, or all of a pause.
    const bool last = i + 1 == trace.frames.size();
    sf.gap_s = last ? interval_s : trace.frames[i + 1].time_s - tf.time_s;
    const bool pause = sf.gap_s > settings.pause_intervals * interval_s;
    const bool rest = !last && same_view(trace.frames[i + 1].view, tf.view);
    sf.resting = pause || rest;
    // A pause adds its gap beyond one interval: all of it in milliseconds, or the pages
    // per interval for each interval it spans.
    const double extra_s = pause ? sf.gap_s - interval_s : 0.0;
    sf.idle_budget_ms = units_per_interval + (settings.idle.unit == IdleBudget::Unit::Pages
                                                  ? extra_s / interval_s * units_per_interval
                                                  : 1e3 * extra_s);
    sf.idle = engine.idle(*clock, clock->now_ms() + sf.idle_budget_ms, sf.resting);
    sf.fallback_complete = engine.fallback().complete();
    sf.resident_pages = std::uint64_t(engine.cache().used_slot_count());
    sf.stored_pages = engine.store().stored_count();
    out.frames.push_back(sf);
    if (settings.progress && !settings.progress("frames", i + 1, trace.frames.size())) {
      out.cancelled = true;
      return out;
    }
  }

  // Scoring, outside the loop: the full-resolution frame of every view.
  if (settings.score) {
    for (std::size_t i = 0; i < out.frames.size(); ++i) {
      SessionFrame& sf = out.frames[i];
      const auto t0 = Clock::now();
      ImageRGBA8 ref = renderer.render_full(sf.frame.view, es.width, es.height);
      sf.reference_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      const SsimResult sc = ssim(composed[i], ref, settings.background);
      sf.ssim = sc.mean;
      sf.object_ssim = sc.object_mean;
      const ImageRGBA8 preview = has_preview[i] ? previews[i]
                                                : renderer.render_preview(sf.frame.view, es.width,
                                                                          es.height, es.preview_lod);
      const SsimResult sp = ssim(preview, ref, settings.background);
      sf.preview_ssim = sp.mean;
      sf.preview_object_ssim = sp.object_mean;
      if (keep) {
        out.references.push_back(std::move(ref));
        out.previews.push_back(preview);
      }
      if (settings.progress && !settings.progress("scoring", i + 1, out.frames.size())) {
        out.cancelled = true;
        return out;
      }
    }
  }
  if (keep) out.composed = std::move(composed);
  return out;
}

SessionSummary summarize(const SessionResult& r) {
  SessionSummary s;
  s.frames = r.frames.size();
  std::vector<double> ms, cache, lf, compose, preview, reference;
  s.min_ssim = 1.0;
  s.min_object_ssim = 1.0;
  for (const SessionFrame& f : r.frames) {
    ms.push_back(f.frame.total_ms);
    cache.push_back(f.frame.cache_ms);
    if (f.frame.light_field_rendered) lf.push_back(f.frame.light_field_ms);
    compose.push_back(f.frame.compose_ms);
    if (f.frame.preview_rendered) preview.push_back(f.frame.preview_ms);
    if (f.ssim >= 0) reference.push_back(f.reference_ms);
    s.mean_missing += f.frame.missing_fraction;
    for (int k = 0; k < kCompositorSourceCount; ++k)
      s.fraction[k] += f.frame.source_fraction(CompositorSource(k));
    s.pages_rendered += f.idle.pages_rendered;
    s.pages_uploaded += f.frame.cache.loaded + f.idle.pages_loaded;
    s.full_frames += f.idle.full_frame_rendered ? 1 : 0;
    if (s.first_complete_fallback_s < 0 && f.fallback_complete)
      s.first_complete_fallback_s = f.frame.time_s;
    if (f.ssim < 0) continue;
    ++s.scored;
    s.mean_ssim += f.ssim;
    s.mean_preview_ssim += f.preview_ssim;
    s.min_ssim = std::min(s.min_ssim, f.ssim);
    s.mean_object_ssim += f.object_ssim;
    s.mean_preview_object_ssim += f.preview_object_ssim;
    s.min_object_ssim = std::min(s.min_object_ssim, f.object_ssim);
    if (f.fallback_complete) {
      ++s.after_fallback;
      const double d = f.preview_ssim - f.ssim;
      s.worst_below_preview = std::max(s.worst_below_preview, d);
      if (d > 0.01) ++s.below_preview;
    }
  }
  if (s.frames) {
    s.mean_missing /= double(s.frames);
    for (double& f : s.fraction) f /= double(s.frames);
  }
  if (s.scored) {
    s.mean_ssim /= double(s.scored);
    s.mean_preview_ssim /= double(s.scored);
    s.mean_object_ssim /= double(s.scored);
    s.mean_preview_object_ssim /= double(s.scored);
  } else {
    s.min_ssim = 0.0;
    s.min_object_ssim = 0.0;
  }
  s.median_frame_ms = lfc::percentile(ms, 0.5);
  s.median_cache_ms = lfc::percentile(cache, 0.5);
  s.median_light_field_ms = lfc::percentile(lf, 0.5);
  s.median_compose_ms = lfc::percentile(compose, 0.5);
  s.median_preview_ms = lfc::percentile(preview, 0.5);
  s.preview_frames = preview.size();
  s.median_reference_ms = lfc::percentile(reference, 0.5);
  s.p95_frame_ms = lfc::percentile(ms, 0.95);
  s.max_frame_ms = ms.empty() ? 0.0 : *std::max_element(ms.begin(), ms.end());
  return s;
}

}  // namespace lfc::engine


namespace lfc::engine {

Trace default_session_trace(int frames, double fps, double pause_s) {
  if (frames < 1 || !(fps > 0.0) || !(pause_s >= 0.0))
    throw Error("default session trace: frames, fps and pause must be positive");
  const int rest_frames = int(std::lround(pause_s * fps));
  const int third = std::max(1, frames / 3);
  Trace t;
  t.frame_rate = fps;
  double az = 30.0;
  int moving = 0;
  for (int i = 0; moving < frames; ++i) {
    TraceFrame f;
    f.time_s = double(i) / fps;
    f.view.azimuth_deg = az;
    f.view.elevation_deg = 30.0 + 15.0 * std::sin(2.0 * M_PI * moving / frames);
    t.frames.push_back(f);
    ++moving;
    az += 30.0 / fps;
    if (moving % third == 0 && moving < 3 * third && moving < frames) {
      // The user stops to look: the same view, frame after frame, for pause_s.
      for (int r = 0; r < rest_frames; ++r) {
        TraceFrame rest = t.frames.back();
        rest.time_s = double(++i) / fps;
        t.frames.push_back(rest);
      }
    }
  }
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "lfcvr session default: orbit 30 deg/s, elevation 30 +- 15, %d moving frames at "
                "%g fps, a %g s rest after each third",
                frames, fps, pause_s);
  t.name = "orbit with rests";
  t.generator = buf;
  validate_trace(t, "default session trace");
  return t;
}

}  // namespace lfc::engine
