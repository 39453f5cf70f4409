#include "vild/logger.h"

#include <cerrno>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

#include "vild/atomic_file.h"
#include "vild/error.h"
#include "vild/run_dir.h"

namespace vild {

namespace {
std::string join(const std::vector<std::string>& xs) {
  std::string out;
  for (size_t i = 0; i < xs.size(); ++i) out += (i ? "," : "") + xs[i];
  return out;
}
}  // namespace

CsvLogger::CsvLogger(const std::string& path, std::vector<std::string> columns, bool append)
    : path_(path), columns_(std::move(columns)) {
  const std::string header = join(columns_);
  bool write_header = true;
  if (append && file_exists(path)) {
    std::ifstream in(path);
    std::string first;
    std::getline(in, first);
    if (!first.empty()) {
      if (first != header && header.rfind(first + ",", 0) == 0) {
        // a run written before this build added columns (e.g. metrics.csv's time/... of a
        // learner): the file gets the new header, and its rows empty fields for the new columns
        const size_t extra =
            columns_.size() - static_cast<size_t>(std::count(first.begin(), first.end(), ',')) - 1;
        std::string text = header + "\n", line;
        while (std::getline(in, line))
          if (!line.empty()) text += line + std::string(extra, ',') + "\n";
        in.close();
        atomic_write_file(path, text);
        first = header;
      }
      VILD_CHECK(first == header, "cannot append to '", path, "': its header is '", first,
                 "', expected '", header, "' (use a new --out directory)");
      write_header = false;
    }
  }
  file_ = std::fopen(path.c_str(), append ? "a" : "w");
  VILD_CHECK(file_ != nullptr, "cannot open '", path, "' for writing");
  if (write_header) {
    if (std::fprintf(file_, "%s\n", header.c_str()) < 0 || std::fflush(file_) != 0) {
      const int err = errno ? errno : EIO;
      std::fclose(file_);
      file_ = nullptr;
      throw IoError(io_error_message("cannot write", path_, err, header.size() + 1), err);
    }
  }
}

CsvLogger::~CsvLogger() {
  if (file_) std::fclose(file_);
}

void CsvLogger::write(const std::vector<double>& values) {
  VILD_CHECK(values.size() == columns_.size(), "CsvLogger: ", values.size(), " values for ",
             columns_.size(), " columns");
  std::string line;
  char buf[40];
  for (size_t i = 0; i < values.size(); ++i) {
    if (i) line += ',';
    if (std::isfinite(values[i])) {
      if (values[i] == std::floor(values[i]) && std::abs(values[i]) < 1e15)
        std::snprintf(buf, sizeof(buf), "%lld", static_cast<long long>(values[i]));
      else
        std::snprintf(buf, sizeof(buf), "%.8g", values[i]);
      line += buf;
    }
  }
  // a full disk (or EIO) is an error naming the file, not a silently torn progress.csv
  if (std::fprintf(file_, "%s\n", line.c_str()) < 0 || std::fflush(file_) != 0) {
    const int err = errno ? errno : EIO;
    throw IoError(io_error_message("cannot append to", path_, err, line.size() + 1), err);
  }
}

void CsvLogger::truncate_after(const std::string& path, double max_step) {
  if (!file_exists(path)) return;
  std::ifstream in(path);
  std::string line, out;
  bool header = true;
  while (std::getline(in, line)) {
    if (header) {
      out += line + "\n";
      header = false;
      continue;
    }
    if (line.empty()) continue;
    const double step = std::strtod(line.c_str(), nullptr);
    // a partial last line (killed mid-write) has no newline and is dropped by getline's caller
    if (step <= max_step) out += line + "\n";
  }
  atomic_write_file(path, out);
}

ProgressLine::ProgressLine(bool enabled, double plain_every_s)
    : enabled_(enabled), tty_(::isatty(STDERR_FILENO) != 0), plain_every_s_(plain_every_s) {}

void ProgressLine::update(const std::string& text) {
  if (!enabled_) return;
  if (tty_) {
    std::string pad = last_len_ > text.size() ? std::string(last_len_ - text.size(), ' ') : "";
    std::fprintf(stderr, "\r%s%s", text.c_str(), pad.c_str());
    std::fflush(stderr);
    last_len_ = text.size();
  } else {
    const double t = now_seconds();
    if (t - last_plain_ >= plain_every_s_) {
      std::fprintf(stderr, "%s\n", text.c_str());
      last_plain_ = t;
    }
  }
}

void ProgressLine::finish() {
  if (enabled_ && tty_ && last_len_ > 0) std::fprintf(stderr, "\n");
  last_len_ = 0;
}

double now_seconds() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = static_cast<long>(seconds + 0.5);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof(buf), "%ldh%02ldm", s / 3600, (s % 3600) / 60);
  else if (s >= 60)
    std::snprintf(buf, sizeof(buf), "%ldm%02lds", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof(buf), "%lds", s);
  return buf;
}

}  // namespace vild
