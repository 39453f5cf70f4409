// the side-by-side report of `vild bench vild|rl` (declared in tools/bench/bench_report.h)
#include "tools/bench/bench_report.h"

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vild/blas_info.h"
#include "vild/error.h"

namespace vild::bench {

BenchReport::BenchReport(std::string title, BenchOptions options)
    : title_(std::move(title)), options_(std::move(options)) {
  for (int threads : options_.threads)
    VILD_CHECK(threads == 1 || threads == 2, "--threads: ", threads,
               " is not a setting the benchmarks time; expected 1 and/or 2");
}

void BenchReport::set(const std::string& key, const std::string& what, int threads, double ms,
                      bool part) {
  auto it = std::find_if(figures_.begin(), figures_.end(),
                         [&](const Figure& f) { return f.key == key; });
  if (it == figures_.end()) {
    Figure f;
    f.key = key, f.what = what, f.part = part;
    it = figures_.insert(figures_.end(), f);
  }
  (threads == 1 ? it->ms_1 : it->ms_2) = ms;
}

void BenchReport::set_phases(const std::string& key, const std::string& label, int threads,
                             const std::vector<std::pair<std::string, double>>& metrics) {
  for (const auto& [name, ms] : metrics) {
    if (name.rfind("time/", 0) != 0 || name == "time/update_ms" || name.size() < 9) continue;
    const std::string phase = name.substr(5, name.size() - 8);
    set(key + "." + phase, label + " " + phase + " (last update)", threads, ms, true);
  }
}

void BenchReport::load_peer() {
  if (options_.peer_file.empty()) return;
  const std::string& path = options_.peer_file;
  std::ifstream in(path);
  VILD_CHECK(in.good(), "--peer: cannot read '", path,
             "' (expected the JSON that ../shared/bench/peer/peer_bench.py writes with --out)");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw Error("--peer: '" + path + "' is not JSON (" + e.what() +
                "); expected the output of peer_bench.py --out FILE");
  }
  VILD_CHECK(j.is_object() && j.contains("runs") && j["runs"].is_object(), "--peer: '", path,
             "' has no \"runs\" object; expected the output of peer_bench.py (runs.threads_1."
             "timings.<benchmark>.median_us)");
  for (int n : {1, 2}) {
    const std::string run = "threads_" + std::to_string(n);
    if (!j["runs"].contains(run) || !j["runs"][run].contains("timings")) continue;
    auto& dst = n == 1 ? peer_1_ : peer_2_;
    for (const auto& [key, v] : j["runs"][run]["timings"].items())
      if (v.is_object() && v.contains("median_us") && v["median_us"].is_number())
        dst.emplace_back(key, v["median_us"].get<double>() * 1e-3);
  }
  VILD_CHECK(!peer_1_.empty() || !peer_2_.empty(), "--peer: '", path,
             "' holds no timings (runs.threads_1.timings / runs.threads_2.timings are missing or "
             "empty); rerun peer_bench.py");
  if (j.contains("machine") && j["machine"].is_object()) {
    const auto& m = j["machine"];
    for (const char* k : {"cpu", "cpu_model", "processor"})
      if (m.contains(k) && m[k].is_string()) peer_machine_ = m[k].get<std::string>();
  }
  if (j.contains("started") && j["started"].is_string())
    peer_machine_ += (peer_machine_.empty() ? "" : ", ") + std::string("taken ") +
                     j["started"].get<std::string>();
}

double BenchReport::peer_ms(const std::string& key, int threads) const {
  for (const auto& [k, ms] : threads == 1 ? peer_1_ : peer_2_)
    if (k == key) return ms;
  return NAN;
}

namespace {

std::string ms_text(double ms) {
  if (!std::isfinite(ms)) return "-";
  return ms >= 100 ? fmt::format("{:.0f}", ms) : ms >= 10 ? fmt::format("{:.1f}", ms)
                                                          : fmt::format("{:.2f}", ms);
}

std::string ratio_text(double peer, double ours) {
  if (!std::isfinite(peer) || !std::isfinite(ours) || ours <= 0) return "";
  return fmt::format("{:.1f}x", peer / ours);
}

}  // namespace

void BenchReport::print(std::ostream& os) const {
  const bool peer = !peer_1_.empty() || !peer_2_.empty();
  os << title_ << "\n  CPU: " << cpu_description() << "\n  BLAS: " << blas_description() << "\n";
  if (peer)
    os << "  authors' code: " << options_.peer_file
       << (peer_machine_.empty() ? "" : " (" + peer_machine_ + ")")
       << "; ratio = authors' ms / ours (times faster), at the same thread count\n";
  os << fmt::format("  {:<60} {:>9} {:>9}", "median wall ms per call", "1 thread", "2 threads");
  if (peer) os << fmt::format(" | {:>9} {:>9} {:>7} {:>7}", "authors 1", "authors 2", "ratio 1",
                              "ratio 2");
  os << "\n";
  for (const auto& f : figures_) {
    const std::string name = f.part ? "  " + f.what : f.what;
    os << fmt::format("  {:<60} {:>9} {:>9}", name.substr(0, 60), ms_text(f.ms_1),
                      ms_text(f.ms_2));
    if (peer && !f.part) {
      const double p1 = peer_ms(f.key, 1), p2 = peer_ms(f.key, 2);
      if (std::isfinite(p1) || std::isfinite(p2))
        os << fmt::format(" | {:>9} {:>9} {:>7} {:>7}", ms_text(p1), ms_text(p2),
                          ratio_text(p1, f.ms_1), ratio_text(p2, f.ms_2));
    }
    if (!f.part) os << "   [" << f.key << "]";
    os << "\n";
  }
  for (const auto& n : notes_) os << "  " << n << "\n";
}

std::string BenchReport::json() const {
  nlohmann::ordered_json j;
  j["tool"] = title_;
  j["cpu"] = cpu_description();
  j["blas"] = blas_description();
  j["threads"] = options_.threads;
  if (!options_.peer_file.empty()) j["peer_file"] = options_.peer_file;
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nullptr; };
  nlohmann::ordered_json figs = nlohmann::ordered_json::object();
  std::string parent;
  for (const auto& f : figures_) {
    nlohmann::ordered_json e;
    e["what"] = f.what.substr(std::min(f.what.find_first_not_of(' '), f.what.size()));
    e["ms_1_thread"] = num(f.ms_1);
    e["ms_2_threads"] = num(f.ms_2);
    if (f.part) {
      e["part_of"] = parent;
    } else {
      parent = f.key;
      const double p1 = peer_ms(f.key, 1), p2 = peer_ms(f.key, 2);
      if (std::isfinite(p1) || std::isfinite(p2)) {
        e["peer_ms_1_thread"] = num(p1);
        e["peer_ms_2_threads"] = num(p2);
        e["ratio_1_thread"] = num(p1 / f.ms_1);
        e["ratio_2_threads"] = num(p2 / f.ms_2);
      }
    }
    figs[f.key] = e;
  }
  j["figures"] = figs;
  j["notes"] = notes_;
  return j.dump(1) + "\n";
}

std::string cpu_description() {
  std::ifstream in("/proc/cpuinfo");
  std::string line, model;
  std::set<std::string> flags;
  while (std::getline(in, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = line.substr(0, line.find_last_not_of(" \t", colon - 1) + 1);
    const std::string value = colon + 2 <= line.size() ? line.substr(colon + 2) : "";
    if (key == "model name" && model.empty()) model = value;
    if (key == "flags" && flags.empty()) {
      std::istringstream fs(value);
      for (std::string f; fs >> f;) flags.insert(f);
    }
  }
  if (model.empty()) model = "unknown CPU";
  const char* simd = flags.count("avx512f") ? "AVX-512" : flags.count("avx2") ? "AVX2" : "no AVX2";
  return fmt::format("{} ({} logical CPUs, {})", model, std::thread::hardware_concurrency(), simd);
}

}  // namespace vild::bench
