// Bounded YAML loading: every YAML text the host reads (topologies, recording descriptions,
// plugin manifests, `--set` values) goes through load_yaml_bounded(), which counts the document's
// nodes with every alias expanded, before any node tree is built, so a small file of nested
// aliases ("billion laughs") is an error naming the file instead of gigabytes and no end.
#pragma once

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <string_view>

namespace kinfuse::core {

/// The bounds: nodes of the document with aliases expanded (maps, lists, scalars, keys counted),
/// and nesting depth with aliases expanded. Far above any real configuration (the shipped ones
/// have a few hundred nodes and a depth below 10).
struct YamlBounds {
  std::size_t max_nodes = 100000;
  std::size_t max_depth = 64;
};

/// Parses `text` (one YAML document; `name` is the file name or `--set ...` for messages) and
/// returns its node tree. Throws DataError "`name`:line:col: ..." when the expanded document
/// exceeds `bounds`, and lets yaml-cpp's YAML::Exception through on a syntax error.
YAML::Node load_yaml_bounded(std::string_view text, std::string_view name,
                             const YamlBounds& bounds = {});

}  // namespace kinfuse::core
