// Conformance checks of the SegmentModel kind (segment_model.hpp): lever arms under reversal of
// the direction of travel, geometry round trips through the parameters.
#include <cmath>
#include <memory>
#include <sstream>

#include "common.hpp"

namespace kinfuse::conformance {
namespace {

using internal::catch_all;
using internal::Caught;
using internal::describe;

/// The raw parameters of the checks: the subject's base values, every quaternion parameter set
/// to a tilted mounting and every point map to non-trivial points (keeping the default map's
/// names, if it has any, so that a model needing particular names still gets them).
RawParams geometry_params(const Subject<SegmentModel>& s) {
  RawParams raw = s.base_params;
  auto given = [&](const std::string& key) {
    for (const auto& kv : raw) {
      if (kv.first == key) return true;
    }
    return false;
  };
  for (const ParamSpec& spec : s.parameters) {
    if (given(spec.name)) continue;
    if (spec.type == ParamType::kQuat) {
      const Quat q = Quat(Eigen::AngleAxisd(0.4, Vec3(0.3, -0.5, 0.8).normalized())).normalized();
      raw.emplace_back(spec.name, to_raw(ParamValue(q)));
    } else if (spec.type == ParamType::kVec3Map) {
      Vec3Map map;
      const Vec3Map* def =
          spec.default_value ? std::get_if<Vec3Map>(&*spec.default_value) : nullptr;
      const Vec3 offsets[] = {Vec3(0.031, 0.215, -0.012), Vec3(-0.024, -0.187, 0.043),
                              Vec3(0.052, -0.061, 0.017)};
      if (def != nullptr && !def->empty()) {
        for (std::size_t i = 0; i < def->size(); ++i) {
          map.emplace_back((*def)[i].first, (*def)[i].second + offsets[i % 3]);
        }
      } else {
        map = {{"proximal_joint", offsets[0]}, {"distal_joint", offsets[1]}};
      }
      raw.emplace_back(spec.name, to_raw(ParamValue(map)));
    }
  }
  return raw;
}

std::shared_ptr<SegmentModel> build(const Subject<SegmentModel>& s, const RawParams& raw,
                                    Params* validated = nullptr) {
  Params p = validate(internal::owner_of(s.manifest), s.parameters, raw);
  if (validated != nullptr) *validated = p;
  return s.factory(p);
}

/// Distance between two unit quaternions as rotations (sign-blind), in coefficient units.
double quat_distance(const Quat& a, const Quat& b) {
  return std::min((a.coeffs() - b.coeffs()).norm(), (a.coeffs() + b.coeffs()).norm());
}

/// A foot-sized insole sample.
InsoleSample insole_sample() {
  InsoleSample ins;
  ins.force = 600.0;
  ins.cop = Vec3(0.06, -0.08, 0.01);
  return ins;
}

/// Compares the geometry of two models; `what` says how b was made.
void expect_same_geometry(const SegmentModel& a, const SegmentModel& b, const std::string& what) {
  constexpr double kTol = 1e-9;
  EXPECT_LT(quat_distance(a.imu_to_segment(), b.imu_to_segment()), kTol)
      << what << ": imu_to_segment() differs";
  ASSERT_EQ(a.point_count(), b.point_count()) << what << ": point_count() differs";
  for (std::size_t i = 0; i < a.point_count(); ++i) {
    EXPECT_EQ(a.point_name(i), b.point_name(i)) << what << ": name of point " << i << " differs";
    EXPECT_LT((a.point(i) - b.point(i)).norm(), kTol)
        << what << ": point '" << a.point_name(i) << "' differs";
  }
  ASSERT_EQ(a.has_contact(), b.has_contact()) << what << ": has_contact() differs";
  if (a.has_contact()) {
    const InsoleSample ins = insole_sample();
    EXPECT_LT((a.contact_lever_arm(nullptr) - b.contact_lever_arm(nullptr)).norm(), kTol)
        << what << ": contact_lever_arm(nullptr) differs";
    EXPECT_LT((a.contact_lever_arm(&ins) - b.contact_lever_arm(&ins)).norm(), kTol)
        << what << ": contact_lever_arm(insole) differs";
  }
}

void check_round_trip(const Subject<SegmentModel>& s) {
  const RawParams raw = geometry_params(s);
  Params p1;
  std::shared_ptr<SegmentModel> m1;
  const Caught c = catch_all([&] { m1 = build(s, raw, &p1); });
  ASSERT_EQ(c.outcome, Caught::Outcome::kReturned)
      << "building the model with a tilted mounting and two points " << describe(c);
  // What the model reads back is what it was given.
  for (const ParamSpec& spec : s.parameters) {
    if (spec.type == ParamType::kQuat && spec.name == "q_si") {
      EXPECT_LT(quat_distance(m1->imu_to_segment(), p1.get_quat(spec.name)), 1e-9)
          << "imu_to_segment() is not the q_si given";
    }
    if (spec.type == ParamType::kVec3Map) {
      for (const auto& [name, v] : p1.get_vec3_map(spec.name)) {
        const PointId i = m1->find_point(name);
        ASSERT_TRUE(i.is_point()) << "point '" << name << "' given in '" << spec.name
                                  << "' is not found by find_point()";
        EXPECT_LT((m1->point(i.index()) - v).norm(), 1e-12)
            << "point '" << name << "' reads back as [" << m1->point(i.index()).transpose()
            << "], given [" << v.transpose() << "]";
      }
    }
  }
  EXPECT_EQ(m1->find_point("no_such_point_conformance"), PointId::none())
      << "find_point() of an unknown name is not PointId::none()";
  // A second model from the first one's parameters written back as configuration values.
  RawParams written;
  for (const auto& [key, value] : p1.values()) written.emplace_back(key, to_raw(value));
  std::shared_ptr<SegmentModel> m2;
  const Caught c2 = catch_all([&] { m2 = build(s, written); });
  ASSERT_EQ(c2.outcome, Caught::Outcome::kReturned)
      << "building from to_raw() of the first model's parameters " << describe(c2);
  expect_same_geometry(*m1, *m2, "a model built from to_raw() of the parameters");
  // A third from the geometry the first reports (mounting and points read back).
  RawParams read_back = written;
  for (auto& [key, value] : read_back) {
    for (const ParamSpec& spec : s.parameters) {
      if (spec.name != key) continue;
      if (spec.type == ParamType::kQuat && key == "q_si") {
        value = to_raw(ParamValue(m1->imu_to_segment()));
      }
      if (spec.type == ParamType::kVec3Map) {
        Vec3Map map = p1.get_vec3_map(key);
        for (auto& [name, v] : map) v = m1->point(m1->find_point(name).index());
        value = to_raw(ParamValue(map));
      }
    }
  }
  std::shared_ptr<SegmentModel> m3;
  const Caught c3 = catch_all([&] { m3 = build(s, read_back); });
  ASSERT_EQ(c3.outcome, Caught::Outcome::kReturned)
      << "building from the geometry read back " << describe(c3);
  expect_same_geometry(*m1, *m3, "a model built from the geometry read back");
}

std::string arms_text(const LeverArms& a) {
  std::ostringstream os;
  os << "r1 [" << a.r1.transpose() << "], r2 [" << a.r2.transpose() << "]";
  return os.str();
}

void check_reversal(const Subject<SegmentModel>& s) {
  std::shared_ptr<SegmentModel> m;
  const Caught c = catch_all([&] { m = build(s, geometry_params(s)); });
  ASSERT_EQ(c.outcome, Caught::Outcome::kReturned) << "building the model " << describe(c);
  std::vector<PointId> ends;
  for (std::size_t i = 0; i < m->point_count(); ++i) ends.push_back(PointId(i));
  if (m->has_contact()) ends.push_back(PointId::contact());
  ASSERT_GE(ends.size(), 2u) << "the model has fewer than two ends (points or contact) to test";
  const InsoleSample ins = insole_sample();
  constexpr double kTol = 1e-12;
  for (PointId entry : ends) {
    for (PointId exit : ends) {
      if (entry == exit) continue;
      for (const InsoleSample* insole : {static_cast<const InsoleSample*>(nullptr), &ins}) {
        const LeverArms fwd = m->lever_arms(entry, exit, insole);
        const LeverArms back = m->lever_arms(exit, entry, insole);
        ASSERT_TRUE(fwd.r1.allFinite() && fwd.r2.allFinite())
            << "non-finite lever arms " << arms_text(fwd) << " from " << entry << " to " << exit;
        EXPECT_LT((back.r1 + fwd.r2).norm(), kTol)
            << "reversed (" << exit << " -> " << entry << ") r1 is not -r2 of " << entry << " -> "
            << exit << ": " << arms_text(fwd) << " vs " << arms_text(back);
        EXPECT_LT((back.r2 + fwd.r1).norm(), kTol)
            << "reversed r2 is not -r1: " << arms_text(fwd) << " vs " << arms_text(back);
      }
      // The sum r1 + r2 is the vector from entry to exit, whatever the IMU's place.
      const LeverArms a = m->lever_arms(entry, exit, &ins);
      auto position = [&](PointId p) {
        return p.is_contact() ? Vec3(-m->contact_lever_arm(&ins)) : m->point(p.index());
      };
      const Vec3 entry_pos = position(entry);
      const Vec3 exit_pos = position(exit);
      EXPECT_LT((a.r1 + a.r2 - (exit_pos - entry_pos)).norm(), kTol)
          << "r1 + r2 is not the vector from the entry to the exit point";
    }
    const LeverArms end = m->lever_arms(entry, PointId::none(), &ins);
    EXPECT_EQ(end.r2, Vec3::Zero()) << "a pass that ends here has a non-zero r2";
  }
  if (m->has_contact()) {
    InsoleSample missing;
    EXPECT_TRUE(m->contact_lever_arm(&missing).allFinite())
        << "contact_lever_arm() with a missing insole sample (NaN) is not finite";
  }
}

void check_no_allocation(const Subject<SegmentModel>& s) {
  if (!internal::allocation_counting_ready()) return;
  auto m = build(s, geometry_params(s));
  const InsoleSample ins = insole_sample();
  const std::size_t n = m->point_count();
  const std::uint64_t before = internal::allocations_now();
  double sum = 0.0;
  for (int k = 0; k < 1000; ++k) {
    if (m->has_contact() && n > 0) {
      const LeverArms a = m->lever_arms(PointId::contact(), PointId(0), &ins);
      sum += a.r1.x() + a.r2.y();
    }
    for (std::size_t entry = 0; entry < n; ++entry) {
      const LeverArms a = m->lever_arms(PointId(entry), PointId((entry + 1) % n), &ins);
      sum += a.r1.x() + a.r2.y();
    }
  }
  const std::uint64_t count = internal::allocations_now() - before;
  EXPECT_EQ(count, 0u) << count << " heap allocations in lever-arm queries (none allowed; " << sum
                       << ")";
}

void check_errors(const Subject<SegmentModel>& s) {
  internal::check_factory_errors(s);
}

}  // namespace

void register_checks(const Subject<SegmentModel>& subject) {
  internal::register_common_checks<SegmentModel>(
      subject, [](const std::shared_ptr<SegmentModel>& m) {
        for (std::size_t i = 0; i < m->point_count(); ++i)
          (void)m->lever_arms(PointId(i), PointId::none());
      });
  const auto s = std::make_shared<const Subject<SegmentModel>>(subject);
  const std::string suite = internal::suite_of(s->manifest);
  auto add = [&](const char* name, void (*check)(const Subject<SegmentModel>&)) {
    detail::register_check(suite, name, [s, check] { check(*s); });
  };
  add("errors_are_sdk_errors_with_messages", check_errors);
  add("reversing_direction_swaps_lever_arms", check_reversal);
  add("geometry_round_trips_through_parameters", check_round_trip);
  add("no_heap_allocation_in_lever_arms", check_no_allocation);
}

}  // namespace kinfuse::conformance
