#include "common.hpp"

#include <cxxabi.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <set>
#include <sstream>

namespace kinfuse::conformance::internal {
namespace {

/// [a-z][a-z0-9_]* (no std::regex: GCC 12 warns inside it under the sanitizers).
bool is_snake_case(const std::string& name) {
  if (name.empty() || name[0] < 'a' || name[0] > 'z') return false;
  for (char c : name) {
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  }
  return true;
}

/// major.minor.patch, optionally followed by -prerelease or +build text.
bool is_version(const std::string& v) {
  std::size_t i = 0;
  for (int part = 0; part < 3; ++part) {
    const std::size_t start = i;
    while (i < v.size() && v[i] >= '0' && v[i] <= '9') ++i;
    if (i == start) return false;
    if (part < 2) {
      if (i >= v.size() || v[i] != '.') return false;
      ++i;
    }
  }
  return i == v.size() || v[i] == '-' || v[i] == '+';
}

bool is_number_type(ParamType t) {
  return t == ParamType::kDouble || t == ParamType::kInt;
}

double default_number(const ParamSpec& spec) {
  if (!spec.default_value) return std::nan("");
  if (const auto* d = std::get_if<double>(&*spec.default_value)) return *d;
  if (const auto* i = std::get_if<std::int64_t>(&*spec.default_value)) {
    return static_cast<double>(*i);
  }
  return std::nan("");
}

/// Whether `value` holds the alternative that `type` declares.
bool holds_declared_type(ParamType type, const ParamValue& value) {
  switch (type) {
    case ParamType::kBool:
      return std::holds_alternative<bool>(value);
    case ParamType::kInt:
      return std::holds_alternative<std::int64_t>(value);
    case ParamType::kDouble:
      return std::holds_alternative<double>(value);
    case ParamType::kString:
      return std::holds_alternative<std::string>(value);
    case ParamType::kVec3:
      return std::holds_alternative<Vec3>(value);
    case ParamType::kQuat:
      return std::holds_alternative<Quat>(value);
    case ParamType::kVec3Map:
      return std::holds_alternative<Vec3Map>(value);
  }
  return false;
}

std::string number_text(double d) {
  std::ostringstream os;
  os.precision(17);
  os << d;
  return os.str();
}

RawValue list_of(std::initializer_list<std::string> items) {
  RawValue v;
  v.kind = RawValue::Kind::kList;
  for (const auto& s : items) v.items.push_back(RawValue::make_scalar(s, "conformance"));
  v.where = "conformance";
  return v;
}

/// A bad value of the wrong type for `spec`, with a short description.
std::pair<RawValue, std::string> wrong_type_value(const ParamSpec& spec) {
  switch (spec.type) {
    case ParamType::kBool:
      return {RawValue::make_scalar("maybe", "conformance"), "'maybe' for a bool"};
    case ParamType::kInt:
      return {RawValue::make_scalar("1.5", "conformance"), "'1.5' for an int"};
    case ParamType::kDouble:
      return {RawValue::make_scalar("not_a_number", "conformance"), "a word for a number"};
    case ParamType::kString:
      return {list_of({"a", "b"}), "a list for a string"};
    case ParamType::kVec3:
      return {list_of({"1", "2"}), "two numbers for a vec3"};
    case ParamType::kQuat:
      return {list_of({"1", "0", "0"}), "three numbers for a quaternion"};
    case ParamType::kVec3Map:
      return {RawValue::make_scalar("7", "conformance"), "a scalar for a map"};
  }
  return {RawValue::make_scalar("?", "conformance"), "?"};
}

/// Raw params: the base with `key` set to `value`.
RawParams with_value(const RawParams& base, const std::string& key, RawValue value) {
  RawParams raw;
  for (const auto& kv : base) {
    if (kv.first != key) raw.push_back(kv);
  }
  raw.emplace_back(key, std::move(value));
  return raw;
}

/// Expects validate() to reject `raw` with a ParameterError about `key`.
void expect_rejected(const Metadata& m, const std::vector<ParamSpec>& specs, const RawParams& raw,
                     const std::string& key, const std::string& what) {
  const Caught c = catch_all([&] { (void)validate(owner_of(m), specs, raw); });
  if (c.outcome == Caught::Outcome::kReturned) {
    ADD_FAILURE() << "parameter '" << key << "': " << what << " was accepted";
    return;
  }
  EXPECT_NE(c.type.find("ParameterError"), std::string::npos)
      << "parameter '" << key << "': " << what << " " << describe(c)
      << " instead of a kinfuse::ParameterError";
  EXPECT_EQ(c.key, key) << "the error for " << what << " names key '" << c.key << "'";
  EXPECT_NE(c.message.find(key), std::string::npos)
      << "the error message for " << what << " does not name '" << key << "': " << c.message;
}

}  // namespace

std::string suite_of(const Metadata& m) {
  return std::string(to_string(m.kind)) + "/" + m.name;
}

std::string owner_of(const Metadata& m) {
  return std::string(to_string(m.kind)) + " " + m.name + " (conformance)";
}

std::string type_name(const std::type_info& info) {
  int status = 0;
  std::unique_ptr<char, void (*)(void*)> name(
      abi::__cxa_demangle(info.name(), nullptr, nullptr, &status), std::free);
  return status == 0 && name ? std::string(name.get()) : std::string(info.name());
}

std::string describe(const Caught& c) {
  switch (c.outcome) {
    case Caught::Outcome::kReturned:
      return "returned normally";
    case Caught::Outcome::kSdkError:
      return "threw " + c.type + " (" + c.message + ")";
    case Caught::Outcome::kOtherException:
      return "threw " + c.type + (c.message.empty() ? "" : " (" + c.message + ")");
  }
  return "?";
}

Params check_params(const Metadata& m, const std::vector<ParamSpec>& specs, const RawParams& base) {
  return validate(owner_of(m), specs, base);
}

bool allocation_counting_ready() {
  if (!allocation_counts().available) {
    ADD_FAILURE() << "allocation counting is not available in this runner (link "
                     "kinfuse::conformance_allocation_hooks into the test executable)";
    return false;
  }
  return true;
}

std::uint64_t allocations_now() {
  return allocation_counts().allocations;
}

void check_metadata(const Metadata& manifest, const Metadata& registry) {
  EXPECT_EQ(manifest.name, registry.name) << "the manifest and the registry disagree on the name";
  EXPECT_EQ(manifest.kind, registry.kind) << "the manifest says " << to_string(manifest.kind)
                                          << ", the registry " << to_string(registry.kind);
  EXPECT_EQ(manifest.version, registry.version)
      << "the manifest says version " << manifest.version << ", the registry " << registry.version;
  EXPECT_TRUE(is_snake_case(registry.name))
      << "plugin name '" << registry.name << "' is not snake_case";
  EXPECT_TRUE(is_version(registry.version))
      << "plugin version '" << registry.version << "' is not major.minor.patch";
}

void check_declaration(const Metadata& /*m*/, const std::vector<ParamSpec>& specs,
                       const RawParams& base) {
  std::set<std::string> seen;
  for (const ParamSpec& spec : specs) {
    const std::string& n = spec.name;
    EXPECT_TRUE(is_snake_case(n)) << "parameter name '" << n << "' is not snake_case";
    EXPECT_TRUE(seen.insert(n).second) << "parameter '" << n << "' is declared twice";
    EXPECT_FALSE(spec.description.empty()) << "parameter '" << n << "' has no description";
    if (spec.required()) {
      bool given = false;
      for (const auto& kv : base) given = given || kv.first == n;
      EXPECT_TRUE(given) << "parameter '" << n
                         << "' has no default (required); give the checks a value with "
                            "--set "
                         << n << "=...";
      continue;
    }
    EXPECT_TRUE(holds_declared_type(spec.type, *spec.default_value))
        << "parameter '" << n << "': the default is not a " << to_string(spec.type);
    if (spec.type == ParamType::kDouble) {
      EXPECT_FALSE(spec.unit.empty())
          << "parameter '" << n << "' (double) has no unit (write \"1\" for a pure number)";
    }
    if (is_number_type(spec.type)) {
      EXPECT_TRUE(std::isfinite(spec.min) || std::isfinite(spec.max))
          << "parameter '" << n << "' declares no range (neither min nor max)";
      EXPECT_LT(spec.min, spec.max) << "parameter '" << n << "': empty range";
      const double d = default_number(spec);
      EXPECT_TRUE(d >= spec.min && d <= spec.max)
          << "parameter '" << n << "': default " << d << " is outside [" << spec.min << ", "
          << spec.max << "]";
    }
    if (spec.type == ParamType::kString && !spec.choices.empty()) {
      const auto* def = std::get_if<std::string>(&*spec.default_value);
      bool listed = false;
      for (const auto& c : spec.choices) listed = listed || (def != nullptr && c == *def);
      EXPECT_TRUE(listed) << "parameter '" << n << "': the default is not among its choices";
    }
  }
}

void check_bad_values_rejected(const Metadata& m, const std::vector<ParamSpec>& specs,
                               const RawParams& base) {
  const Caught good = catch_all([&] { (void)validate(owner_of(m), specs, base); });
  ASSERT_EQ(good.outcome, Caught::Outcome::kReturned)
      << "the parameters the bad values are varied from do not validate: " << describe(good);
  // An unknown key.
  const std::string unknown = "no_such_parameter_conformance";
  expect_rejected(m, specs, with_value(base, unknown, RawValue::make_scalar("1", "conformance")),
                  unknown, "an unknown key");
  for (const ParamSpec& spec : specs) {
    const auto [wrong, what] = wrong_type_value(spec);
    expect_rejected(m, specs, with_value(base, spec.name, wrong), spec.name, what);
    if (is_number_type(spec.type)) {
      const bool is_int = spec.type == ParamType::kInt;
      auto text = [&](double v) {
        return is_int ? std::to_string(static_cast<long long>(v)) : number_text(v);
      };
      if (std::isfinite(spec.min)) {
        const double below =
            is_int ? spec.min - 1.0 : spec.min - std::max(1.0, std::abs(spec.min)) * 0.5;
        expect_rejected(m, specs,
                        with_value(base, spec.name, RawValue::make_scalar(text(below), "conf")),
                        spec.name, "a value below the minimum (" + text(below) + ")");
      }
      if (std::isfinite(spec.max)) {
        const double above =
            is_int ? spec.max + 1.0 : spec.max + std::max(1.0, std::abs(spec.max)) * 0.5;
        expect_rejected(m, specs,
                        with_value(base, spec.name, RawValue::make_scalar(text(above), "conf")),
                        spec.name, "a value above the maximum (" + text(above) + ")");
      }
      if (spec.type == ParamType::kDouble) {
        expect_rejected(m, specs, with_value(base, spec.name, RawValue::make_scalar("nan", "c")),
                        spec.name, "'nan'");
      }
    }
    if (spec.type == ParamType::kString && !spec.choices.empty()) {
      expect_rejected(m, specs,
                      with_value(base, spec.name, RawValue::make_scalar("no_such_choice", "c")),
                      spec.name, "a string that is not among the choices");
    }
  }
}

}  // namespace kinfuse::conformance::internal
