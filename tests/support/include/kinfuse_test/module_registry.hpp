// Test support: open a plugin module directly (dlopen, kept open for the process lifetime) and
// read its registry, for tests that check a library's exported classes without the host loader.
#pragma once

#include <dlfcn.h>

#include <cstddef>
#include <string_view>

#include "kinfuse/plugin.hpp"

namespace kinfuse::testing {

/// The registry of the module at `path`, or nullptr (dlerror() says why).
inline const PluginLibraryInfo* load_registry(const char* path) {
  void* handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) return nullptr;
  auto* entry = reinterpret_cast<PluginEntryFn*>(dlsym(handle, kPluginEntrySymbol));
  return entry == nullptr ? nullptr : entry();
}

/// The class named `name` in `info`, or nullptr.
inline const PluginClassInfo* find_class(const PluginLibraryInfo& info, std::string_view name) {
  for (std::size_t i = 0; i < info.class_count; ++i) {
    if (name == info.classes[i].name) return &info.classes[i];
  }
  return nullptr;
}

}  // namespace kinfuse::testing
