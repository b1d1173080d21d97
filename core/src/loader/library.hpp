// Private to the loader: one opened plugin library and its registry.
#pragma once

#include <boost/dll/shared_library.hpp>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "kinfuse/plugin.hpp"
#include "kinfuse_core/loader.hpp"

namespace kinfuse::core::detail {

/// A plugin library opened with RTLD_NODELETE (never unmapped) and its registry.
struct OpenedLibrary {
  std::filesystem::path path;               ///< absolute, normalised
  boost::dll::shared_library handle;        ///< keeps the library referenced
  const PluginLibraryInfo* info = nullptr;  ///< the registry (constant data in the library)
};

/// Opens `path` and reads its registry symbol. Throws LibraryLoadError (missing file, dlopen
/// failure), MissingSymbolError (no `kinfuse_plugin_library_v1`) or LoaderError (null registry).
/// `listed_in` names the manifest that led here, for the messages (may be empty).
std::shared_ptr<OpenedLibrary> open_library(const std::filesystem::path& path,
                                            const std::filesystem::path& listed_in);

/// "major.minor.patch" of the registry's SDK version.
std::string sdk_version_text(const PluginLibraryInfo& info);

/// Throws VersionMismatchError / AbiMismatchError if the library cannot work with this host:
/// another SDK major version, a newer SDK minor version, or another ABI tag.
void check_compatible(const OpenedLibrary& library);

/// The registry's classes as descriptions (manifest and sdk_version filled from the library).
/// Throws DuplicatePluginError for two classes of one name, LoaderError for a malformed entry.
std::vector<PluginDescription> describe_classes(const OpenedLibrary& library);

/// The registry entry called `name`, or nullptr.
const PluginClassInfo* find_class(const OpenedLibrary& library, std::string_view name);

/// "a, b, c": the class names of the registry (for messages).
std::string class_names(const OpenedLibrary& library);

}  // namespace kinfuse::core::detail
