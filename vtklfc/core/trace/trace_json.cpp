#include "vtklfc/core/trace/trace_json.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "vtklfc/core/atomic_file.h"
#include "vtklfc/core/error.h"

namespace lfc {

namespace {

constexpr const char* kFormat = "lfcvr-trace";
constexpr int kVersion = 1;
constexpr const char* kTimeKey = "time";

// Shortest text that reads back as the same double (nlohmann's number serialiser).
std::string number_text(double v) {
  return nlohmann::json(v).dump();
}

std::string quoted(const std::string& s) {
  return nlohmann::json(s).dump();
}

double frame_number(const nlohmann::json& frame, const char* key, const std::string& where) {
  const auto it = frame.find(key);
  if (it == frame.end()) throw Error(where + "missing \"" + key + "\"");
  if (!it->is_number()) throw Error(where + "\"" + key + "\" is not a number: " + it->dump());
  const double v = it->get<double>();
  if (!std::isfinite(v)) throw Error(where + "\"" + key + "\" is not finite");
  return v;
}

}  // namespace

std::string trace_to_json(const Trace& trace) {
  validate_trace(trace);
  std::string out;
  out.reserve(64 + trace.frames.size() * 120);
  out += "{\"format\": \"";
  out += kFormat;
  out += "\", \"version\": " + std::to_string(kVersion) + ",\n";
  out += " \"name\": " + quoted(trace.name) + ",\n";
  out += " \"generator\": " + quoted(trace.generator) + ",\n";
  out += " \"frame_rate\": " + number_text(trace.frame_rate) + ",\n";
  out += " \"frames\": [\n";
  for (std::size_t i = 0; i < trace.frames.size(); ++i) {
    const TraceFrame& f = trace.frames[i];
    out += "  {\"";
    out += kTimeKey;
    out += "\": " + number_text(f.time_s);
    for (int p = 0; p < ViewParams::kCount; ++p) {
      out += ", \"";
      out += ViewParams::name(p);
      out += "\": " + number_text(f.view.get(p));
    }
    out += i + 1 < trace.frames.size() ? "},\n" : "}\n";
  }
  out += " ]}\n";
  return out;
}

Trace trace_from_json(const std::string& text, const std::string& source) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(source + ": not valid JSON: " + e.what());
  }
  if (!doc.is_object()) throw Error(source + ": a trace must be a JSON object");
  if (doc.contains("format") && doc["format"] != kFormat)
    throw Error(source + ": format is " + doc["format"].dump() + ", expected \"" + kFormat + "\"");
  if (doc.contains("version") && doc["version"] != kVersion)
    throw Error(source + ": trace version " + doc["version"].dump() + " is not supported (" +
                std::to_string(kVersion) + " is)");
  Trace trace;
  if (doc.contains("name")) {
    if (!doc["name"].is_string()) throw Error(source + ": \"name\" is not a string");
    trace.name = doc["name"].get<std::string>();
  }
  if (doc.contains("generator")) {
    if (!doc["generator"].is_string()) throw Error(source + ": \"generator\" is not a string");
    trace.generator = doc["generator"].get<std::string>();
  }
  trace.frame_rate = frame_number(doc, "frame_rate", source + ": ");
  if (!(trace.frame_rate > 0.0))
    throw Error(source + ": frame rate must be positive, got " + doc["frame_rate"].dump());
  const auto frames = doc.find("frames");
  if (frames == doc.end()) throw Error(source + ": missing \"frames\"");
  if (!frames->is_array()) throw Error(source + ": \"frames\" is not an array");
  if (frames->size() > kMaxTraceFrames)
    throw Error(source + ": " + std::to_string(frames->size()) + " frames, more than the " +
                std::to_string(kMaxTraceFrames) + " a trace may have");
  trace.frames.reserve(frames->size());
  for (std::size_t i = 0; i < frames->size(); ++i) {
    const nlohmann::json& f = (*frames)[i];
    const std::string where = source + ": frame " + std::to_string(i) + ": ";
    if (!f.is_object()) throw Error(where + "not a JSON object");
    TraceFrame frame;
    frame.time_s = frame_number(f, kTimeKey, where);
    for (int p = 0; p < ViewParams::kCount; ++p)
      frame.view.set(p, frame_number(f, ViewParams::name(p), where));
    trace.frames.push_back(frame);
  }
  validate_trace(trace, source);
  return trace;
}

Trace read_trace(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw Error(path + ": is a folder, not a trace file");
  // The size is checked before reading: a parsed JSON document takes many times its text,
  // and a multi-gigabyte trace would end in bad_alloc instead of this message.
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxTraceFileBytes)
    throw Error(path + ": trace file of " + std::to_string(size >> 20) + " MiB, more than the " +
                std::to_string(kMaxTraceFileBytes >> 20) + " MiB (about " +
                std::to_string(kMaxTraceFrames) + " frames) a trace may have");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open trace file: " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error(path + ": read failed");
  return trace_from_json(text.str(), path);
}

void write_trace(const std::string& path, const Trace& trace) {
  validate_trace(trace, path);
  write_text_file(path, trace_to_json(trace));
}

}  // namespace lfc
