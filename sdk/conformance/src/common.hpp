// Checks every plugin kind shares: metadata agreement, the parameter declaration, validation of
// defaults and of bad values, error types, repeated construction. Private to the suite.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <string>
#include <typeinfo>
#include <vector>

#include "kinfuse/conformance.hpp"

namespace kinfuse::conformance::internal {

/// "filter/model_ekf".
std::string suite_of(const Metadata& m);
/// Owner text used in validation messages.
std::string owner_of(const Metadata& m);

/// What a call did: returned, threw a kinfuse error (with its message), or threw anything else.
struct Caught {
  enum class Outcome { kReturned, kSdkError, kOtherException } outcome = Outcome::kReturned;
  std::string type;     ///< dynamic type of the exception (demangled where possible)
  std::string message;  ///< what()
  std::string key;      ///< ParameterError::key() where it was one
};

/// Demangled name of a type_info.
std::string type_name(const std::type_info& info);

/// Runs `f`, sorting what it throws.
template <class F>
Caught catch_all(F&& f) {
  Caught c;
  try {
    f();
  } catch (const ParameterError& e) {
    c = {Caught::Outcome::kSdkError, type_name(typeid(e)), e.what(), e.key()};
  } catch (const Error& e) {
    c = {Caught::Outcome::kSdkError, type_name(typeid(e)), e.what(), {}};
  } catch (const std::exception& e) {
    c = {Caught::Outcome::kOtherException, type_name(typeid(e)), e.what(), {}};
  } catch (...) {
    c = {Caught::Outcome::kOtherException, "(not a std::exception)", {}, {}};
  }
  return c;
}

/// A readable account of a Caught for failure messages.
std::string describe(const Caught& c);

/// The plugin's parameters for the checks: the declaration's defaults with the subject's base
/// values over them (throws ParameterError like validate()).
Params check_params(const Metadata& m, const std::vector<ParamSpec>& specs, const RawParams& base);

/// Allocation count now; ADD_FAILURE()s and returns false when counting is not linked in.
bool allocation_counting_ready();
std::uint64_t allocations_now();

/// The checks on the declaration alone (no object needed).
void check_declaration(const Metadata& m, const std::vector<ParamSpec>& specs,
                       const RawParams& base);
void check_bad_values_rejected(const Metadata& m, const std::vector<ParamSpec>& specs,
                               const RawParams& base);
void check_metadata(const Metadata& manifest, const Metadata& registry);

/// Factory calls with broken Params (missing keys, wrong value types) end in a kinfuse error or
/// succeed, never in another exception.
template <class Kind>
void check_factory_errors(const Subject<Kind>& s) {
  const Caught empty = catch_all([&] { (void)s.factory(Params{}); });
  EXPECT_NE(empty.outcome, Caught::Outcome::kOtherException)
      << "the factory, given no parameters at all, " << describe(empty)
      << " instead of a kinfuse::ParameterError";
  if (empty.outcome == Caught::Outcome::kSdkError) {
    EXPECT_FALSE(empty.message.empty()) << "a kinfuse error without a message";
  }
  const Params good = check_params(s.manifest, s.parameters, s.base_params);
  for (const auto& [key, value] : good.values()) {
    Params broken = good;
    // A value of another variant alternative than declared: a bool for anything but a bool.
    if (std::holds_alternative<bool>(value)) {
      broken.set(key, std::string("not a bool"));
    } else {
      broken.set(key, true);
    }
    const Caught c = catch_all([&] { (void)s.factory(broken); });
    EXPECT_NE(c.outcome, Caught::Outcome::kOtherException)
        << "the factory, given parameter '" << key << "' with the wrong type, " << describe(c)
        << " instead of a kinfuse error";
  }
}

/// Builds and destroys the plugin `rounds` times (running `exercise` on each object) and checks
/// that the number of live allocations does not grow after the first rounds.
template <class Kind>
void check_no_leak(const Subject<Kind>& s,
                   const std::function<void(const std::shared_ptr<Kind>&)>& exercise) {
  if (!allocation_counting_ready()) return;
  const Params params = check_params(s.manifest, s.parameters, s.base_params);
  auto round = [&] {
    std::shared_ptr<Kind> object = s.factory(params);
    if (exercise) exercise(object);
  };
  constexpr int kWarmUp = 3;
  constexpr int kRounds = 60;
  for (int i = 0; i < kWarmUp; ++i) round();
  const AllocationCounts before = allocation_counts();
  for (int i = 0; i < kRounds; ++i) round();
  const AllocationCounts after = allocation_counts();
  const auto live_before = static_cast<long long>(before.allocations - before.deallocations);
  const auto live_after = static_cast<long long>(after.allocations - after.deallocations);
  EXPECT_LE(live_after - live_before, 0)
      << kRounds << " rounds of construction and destruction left " << live_after - live_before
      << " more live allocations";
}

/// Registers the shared checks of one subject.
template <class Kind>
void register_common_checks(const Subject<Kind>& subject,
                            std::function<void(const std::shared_ptr<Kind>&)> exercise) {
  const auto s = std::make_shared<const Subject<Kind>>(subject);
  const std::string suite = suite_of(s->manifest);
  detail::register_check(suite, "manifest_matches_registry_and_factory", [s] {
    check_metadata(s->manifest, s->registry);
    std::shared_ptr<Kind> object;
    const Caught c = catch_all(
        [&] { object = s->factory(check_params(s->manifest, s->parameters, s->base_params)); });
    ASSERT_EQ(c.outcome, Caught::Outcome::kReturned)
        << "the factory with default parameters " << describe(c);
    ASSERT_NE(object, nullptr) << "the factory returned null";
    EXPECT_EQ(object->kind(), s->manifest.kind)
        << "the factory made a " << to_string(object->kind()) << " but the manifest says "
        << to_string(s->manifest.kind);
    if (s->host_factory) {
      std::shared_ptr<Plugin> hosted;
      const Caught h = catch_all([&] {
        hosted = s->host_factory(check_params(s->manifest, s->parameters, s->base_params));
      });
      ASSERT_EQ(h.outcome, Caught::Outcome::kReturned)
          << "creating it through the host's loader " << describe(h);
      ASSERT_NE(hosted, nullptr);
      EXPECT_EQ(hosted->kind(), s->manifest.kind);
    }
  });
  detail::register_check(suite, "parameters_declared_with_defaults_units_ranges",
                         [s] { check_declaration(s->manifest, s->parameters, s->base_params); });
  detail::register_check(suite, "defaults_validate", [s] {
    Params p;
    const Caught v =
        catch_all([&] { p = check_params(s->manifest, s->parameters, s->base_params); });
    ASSERT_EQ(v.outcome, Caught::Outcome::kReturned) << "validating the defaults " << describe(v);
    for (const ParamSpec& spec : s->parameters) {
      EXPECT_TRUE(p.has(spec.name)) << "validated parameters lack '" << spec.name << "'";
    }
    const Caught c = catch_all([&] { (void)s->factory(p); });
    EXPECT_EQ(c.outcome, Caught::Outcome::kReturned)
        << "the factory, given the validated defaults, " << describe(c);
  });
  detail::register_check(suite, "bad_parameter_values_rejected", [s] {
    check_bad_values_rejected(s->manifest, s->parameters, s->base_params);
  });
  detail::register_check(suite, "repeated_construction_does_not_leak",
                         [s, exercise] { check_no_leak<Kind>(*s, exercise); });
}

}  // namespace kinfuse::conformance::internal
