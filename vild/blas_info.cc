#include "vild/blas_info.h"

#include <dlfcn.h>

#include <cstdlib>

namespace vild {

namespace {

/// calls `char* f()` exported by a loaded library, "" if no library exports it
std::string call_string_function(const char* symbol) {
  using Fn = char* (*)();
  void* p = dlsym(RTLD_DEFAULT, symbol);
  if (!p) return "";
  const char* s = reinterpret_cast<Fn>(p)();
  return s ? std::string(s) : std::string();
}

}  // namespace

std::string openblas_core_name() { return call_string_function("openblas_get_corename"); }

std::string openblas_version() {
  std::string config = call_string_function("openblas_get_config");  // "OpenBLAS 0.3.21 ..."
  const auto first = config.find(' ');
  const auto second = first == std::string::npos ? first : config.find(' ', first + 1);
  if (second != std::string::npos) config.resize(second);
  return config;
}

std::string blas_description() {
  const std::string core = openblas_core_name();
  if (core.empty()) return "not OpenBLAS";
  const std::string version = openblas_version();
  std::string s = (version.empty() ? std::string("OpenBLAS") : version) + ", core " + core;
  const char* set = std::getenv("OPENBLAS_CORETYPE");
  s += set && *set ? std::string(" (OPENBLAS_CORETYPE=") + set + ")" : " (its own choice)";
  return s;
}

}  // namespace vild
