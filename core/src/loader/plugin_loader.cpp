// PluginLoader: discovery through manifests, lazy loading, checked creation (loader.hpp).
#include <algorithm>
#include <boost/dll/runtime_symbol_info.hpp>
#include <cstdlib>
#include <map>
#include <system_error>

#include "kinfuse_core/loader.hpp"
#include "library.hpp"

#ifndef KINFUSE_PLUGIN_SUBDIR
#error "KINFUSE_PLUGIN_SUBDIR must be defined by the build (lib/kinfuse/plugins)"
#endif

namespace kinfuse::core {
namespace {

/// The manifest files of one directory, sorted by name (so discovery is deterministic).
std::vector<std::filesystem::path> manifests_in(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return out;
  const std::string suffix = kManifestSuffix;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    std::error_code type_ec;
    if (name.size() > suffix.size() &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0 &&
        entry.is_regular_file(type_ec)) {
      out.push_back(entry.path());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// `dirs` without repeats of one directory (compared after resolving links), order kept.
std::vector<std::filesystem::path> unique_dirs(const std::vector<std::filesystem::path>& dirs) {
  std::vector<std::filesystem::path> out;
  std::vector<std::filesystem::path> resolved;
  for (const auto& dir : dirs) {
    std::error_code ec;
    std::filesystem::path key = std::filesystem::weakly_canonical(dir, ec);
    if (ec) key = std::filesystem::absolute(dir).lexically_normal();
    if (std::find(resolved.begin(), resolved.end(), key) != resolved.end()) continue;
    resolved.push_back(key);
    out.push_back(dir);
  }
  return out;
}

std::string origin_of(const PluginDescription& d) {
  return d.manifest.empty() ? "library " + d.library.string() : "manifest " + d.manifest.string();
}

/// Deletes a plugin object, holding its library while the object lives.
struct LibraryBoundDeleter {
  std::shared_ptr<detail::OpenedLibrary> library;
  void operator()(Plugin* object) const { delete object; }
};

bool kind_order(const PluginDescription& a, const PluginDescription& b) {
  if (a.kind != b.kind) return static_cast<int>(a.kind) < static_cast<int>(b.kind);
  return a.name < b.name;
}

}  // namespace

struct PluginLoader::Impl {
  std::vector<std::filesystem::path> search_paths;
  std::vector<PluginDescription> plugins;  // sorted by kind, then name
  /// Opened, checked libraries by absolute path. Objects handed out share ownership.
  std::map<std::filesystem::path, std::shared_ptr<detail::OpenedLibrary>> libraries;

  void add_description(PluginDescription d) {
    for (const auto& seen : plugins) {
      if (seen.name == d.name) {
        throw DuplicatePluginError("plugin name '" + d.name + "' is declared twice: in " +
                                   origin_of(seen) + " and in " + origin_of(d));
      }
    }
    plugins.insert(std::upper_bound(plugins.begin(), plugins.end(), d, kind_order), std::move(d));
  }

  /// The library of `d`, opened and checked against this host once.
  std::shared_ptr<detail::OpenedLibrary> library_of(const PluginDescription& d) {
    auto it = libraries.find(d.library);
    if (it != libraries.end()) return it->second;
    auto library = detail::open_library(d.library, d.manifest);
    detail::check_compatible(*library);
    return libraries.emplace(d.library, std::move(library)).first->second;
  }

  /// The registry entry of `d`, checked against what its manifest says.
  const PluginClassInfo& class_of(const PluginDescription& d,
                                  const detail::OpenedLibrary& library) const {
    const PluginClassInfo* c = detail::find_class(library, d.name);
    if (c == nullptr) {
      throw PluginNotFoundError(
          "plugin '" + d.name + "' is listed in " + origin_of(d) + " but library " +
          library.path.string() +
          " does not provide it (it provides: " + detail::class_names(library) + ")");
    }
    if (c->kind != d.kind) {
      throw WrongKindError(origin_of(d) + " says plugin '" + d.name + "' is a " +
                           to_string(d.kind) + ", but library " + library.path.string() +
                           " registers it as a " + to_string(c->kind) +
                           " (stale manifest: rebuild the plugin)");
    }
    const std::string version = c->version == nullptr ? "" : c->version;
    if (version != d.version) {
      throw ManifestError(origin_of(d) + " says plugin '" + d.name + "' has version " + d.version +
                          ", but library " + library.path.string() + " registers version " +
                          version + " (stale manifest: rebuild the plugin)");
    }
    return *c;
  }
};

PluginLoader::PluginLoader(std::vector<std::filesystem::path> search_paths)
    : impl_(std::make_unique<Impl>()) {
  impl_->search_paths = unique_dirs(search_paths);
  for (const auto& dir : impl_->search_paths) {
    for (const auto& file : manifests_in(dir)) {
      Manifest manifest = read_manifest(file);
      for (auto& d : manifest.plugins) impl_->add_description(std::move(d));
    }
  }
}

PluginLoader::~PluginLoader() = default;
PluginLoader::PluginLoader(PluginLoader&&) noexcept = default;
PluginLoader& PluginLoader::operator=(PluginLoader&&) noexcept = default;

std::vector<std::filesystem::path> PluginLoader::default_search_paths(
    const std::vector<std::filesystem::path>& from_config) {
  std::vector<std::filesystem::path> out;
  if (const char* env = std::getenv("KINFUSE_PLUGIN_PATH")) {
    std::string_view rest = env;
    while (!rest.empty()) {
      const std::size_t colon = rest.find(':');
      const std::string_view dir = rest.substr(0, colon);
      if (!dir.empty()) out.emplace_back(dir);
      if (colon == std::string_view::npos) break;
      rest.remove_prefix(colon + 1);
    }
  }
  out.insert(out.end(), from_config.begin(), from_config.end());
  boost::dll::fs::error_code ec;
  const boost::dll::fs::path exe = boost::dll::program_location(ec);
  if (!ec) {
    const std::filesystem::path exe_dir = std::filesystem::path(exe.string()).parent_path();
    out.push_back((exe_dir / ".." / KINFUSE_PLUGIN_SUBDIR).lexically_normal());
  }
  return out;
}

const std::vector<std::filesystem::path>& PluginLoader::search_paths() const {
  return impl_->search_paths;
}

const std::vector<PluginDescription>& PluginLoader::plugins() const {
  return impl_->plugins;
}

const PluginDescription& PluginLoader::find(std::string_view name) const {
  for (const auto& d : impl_->plugins) {
    if (d.name == name) return d;
  }
  std::string known;
  for (const auto& d : impl_->plugins) known += (known.empty() ? "" : ", ") + d.name;
  std::string paths;
  for (const auto& p : impl_->search_paths) paths += (paths.empty() ? "" : ", ") + p.string();
  throw PluginNotFoundError("no plugin named '" + std::string(name) +
                            "' (known plugins: " + (known.empty() ? "none" : known) +
                            "; searched: " + (paths.empty() ? "no directories" : paths) + ")");
}

std::vector<PluginDescription> PluginLoader::add_library(const std::filesystem::path& library) {
  auto opened = detail::open_library(library, {});
  detail::check_compatible(*opened);
  std::vector<PluginDescription> added = detail::describe_classes(*opened);
  for (const auto& d : added) {
    for (const auto& seen : impl_->plugins) {
      if (seen.name == d.name && seen.library != d.library) {
        throw DuplicatePluginError("plugin name '" + d.name + "' is declared twice: in " +
                                   origin_of(seen) + " and in " + origin_of(d));
      }
    }
  }
  // A library already known through its manifest keeps its manifest entries.
  for (const auto& d : added) {
    const bool known =
        std::any_of(impl_->plugins.begin(), impl_->plugins.end(),
                    [&](const PluginDescription& seen) { return seen.name == d.name; });
    if (!known) impl_->add_description(d);
  }
  impl_->libraries.emplace(opened->path, opened);
  return added;
}

std::vector<ParamSpec> PluginLoader::parameters(std::string_view name) {
  const PluginDescription& d = find(name);
  const auto library = impl_->library_of(d);
  const PluginClassInfo& c = impl_->class_of(d, *library);
  try {
    return c.parameters();
  } catch (const std::exception& e) {
    throw FactoryError("plugin '" + d.name + "' (library " + library->path.string() +
                       "): its parameter declaration threw: " + e.what());
  } catch (...) {
    throw FactoryError("plugin '" + d.name + "' (library " + library->path.string() +
                       "): its parameter declaration threw a non-standard exception");
  }
}

std::shared_ptr<Plugin> PluginLoader::create_any(std::string_view name, PluginKind kind,
                                                 const Params& params) {
  const PluginDescription& d = find(name);
  if (d.kind != kind) {
    throw WrongKindError("plugin '" + d.name + "' (" + origin_of(d) + ") is a " +
                         to_string(d.kind) + ", but a " + to_string(kind) + " is needed here");
  }
  auto library = impl_->library_of(d);
  const PluginClassInfo& c = impl_->class_of(d, *library);
  const std::string who = "plugin '" + d.name + "' (library " + library->path.string() + ")";
  Plugin* object = nullptr;
  try {
    object = c.create(params);
  } catch (const std::exception& e) {
    throw FactoryError(who + " failed to construct: " + e.what());
  } catch (...) {
    throw FactoryError(who + " failed to construct: it threw a non-standard exception");
  }
  if (object == nullptr) throw FactoryError(who + ": its factory returned no object");
  // The deleter holds the library: the object is destroyed before the library is released.
  std::shared_ptr<Plugin> owned(object, LibraryBoundDeleter{library});
  if (owned->kind() != kind) {
    throw WrongKindError(who + " made an object of kind " + std::string(to_string(owned->kind())) +
                         " instead of " + to_string(kind));
  }
  return owned;
}

}  // namespace kinfuse::core
