#include "kinfuse_csv/csv_columns.hpp"

#include <array>
#include <numbers>

#include "kinfuse/errors.hpp"

namespace kinfuse::csv {
namespace {

/// Standard gravity, the definition of the unit g (m/s^2 per g).
constexpr double kStandardGravity = 9.80665;
constexpr double kDegree = std::numbers::pi / 180.0;

struct UnitEntry {
  const char* unit;
  double scale;
};

struct QuantityEntry {
  Quantity quantity;
  const char* marker;  // "_gyr_" etc., searched from the right
  std::array<UnitEntry, 4> units;
  int unit_count;
};

// Quantities written `<src><marker><axis>_<unit>` (or `<src><marker><unit>` for force).
constexpr std::array<QuantityEntry, 7> kQuantities{{
    {Quantity::kGyr, "_gyr_", {{{"rad_s", 1.0}, {"deg_s", kDegree}}}, 2},
    {Quantity::kAcc, "_acc_", {{{"m_s2", 1.0}, {"g", kStandardGravity}}}, 2},
    {Quantity::kMag, "_mag_", {{{"uT", 1.0}, {"nT", 1e-3}, {"gauss", 100.0}, {"au", 1.0}}}, 4},
    {Quantity::kForce, "_force_", {{{"n", 1.0}, {"N", 1.0}}}, 2},
    {Quantity::kCop, "_cop_", {{{"m", 1.0}}}, 1},
    {Quantity::kRefPos, "_ref_pos_", {{{"m", 1.0}}}, 1},
    {Quantity::kRefAngle, "_ref_angle_", {{{"deg", kDegree}, {"rad", 1.0}}}, 2},
}};

[[noreturn]] void fail(std::string_view where, std::string_view name, const std::string& why) {
  throw DataError(std::string(where) + ": column '" + std::string(name) + "': " + why);
}

int xyz_axis(std::string_view axis) {
  if (axis == "x") return 0;
  if (axis == "y") return 1;
  if (axis == "z") return 2;
  return -1;
}

std::string accepted_units(const QuantityEntry& entry) {
  std::string s;
  for (int i = 0; i < entry.unit_count; ++i) {
    s += (i == 0 ? "" : ", ") + std::string(entry.units[static_cast<std::size_t>(i)].unit);
  }
  return s;
}

// Rightmost position of `marker` in `name` that leaves a non-empty source before it, or npos.
std::size_t rightmost(std::string_view name, std::string_view marker) {
  const std::size_t pos = name.rfind(marker);
  return pos == 0 ? std::string_view::npos : pos;
}

ColumnName parse_marked(std::string_view name, const QuantityEntry& entry, std::size_t pos,
                        std::string_view where) {
  ColumnName col;
  col.quantity = entry.quantity;
  col.source = std::string(name.substr(0, pos));
  std::string_view rest = name.substr(pos + std::string_view(entry.marker).size());
  if (entry.quantity != Quantity::kForce) {
    const std::size_t sep = rest.find('_');
    if (sep == std::string_view::npos) {
      fail(where, name,
           std::string("expected <source>_") + to_string(entry.quantity) +
               "_<axis>_<unit> with unit one of " + accepted_units(entry) +
               ", the unit is missing");
    }
    const std::string_view axis = rest.substr(0, sep);
    rest = rest.substr(sep + 1);
    if (entry.quantity == Quantity::kRefAngle) {
      if (axis.empty()) fail(where, name, "the joint axis name is empty");
    } else {
      col.axis = xyz_axis(axis);
      if (col.axis < 0) {
        fail(where, name,
             "axis '" + std::string(axis) + "' is not x, y or z for " + to_string(entry.quantity));
      }
    }
  }
  col.unit = std::string(rest);
  for (int i = 0; i < entry.unit_count; ++i) {
    const UnitEntry& unit = entry.units[static_cast<std::size_t>(i)];
    if (rest == unit.unit) {
      col.scale = unit.scale;
      return col;
    }
  }
  fail(where, name,
       "unknown unit '" + std::string(rest) + "' for " + to_string(entry.quantity) +
           " (accepted: " + accepted_units(entry) + ")");
}

}  // namespace

const char* to_string(Quantity quantity) {
  switch (quantity) {
    case Quantity::kTime:
      return "time";
    case Quantity::kGyr:
      return "gyr";
    case Quantity::kAcc:
      return "acc";
    case Quantity::kMag:
      return "mag";
    case Quantity::kImuNew:
      return "imu_new";
    case Quantity::kForce:
      return "force";
    case Quantity::kCop:
      return "cop";
    case Quantity::kRefQ:
      return "ref_q";
    case Quantity::kRefPos:
      return "ref_pos";
    case Quantity::kRefAngle:
      return "ref_angle";
    case Quantity::kOther:
      return "other";
  }
  return "other";
}

ColumnName parse_column_name(std::string_view name, std::string_view time_column,
                             std::string_view where) {
  ColumnName col;
  if (name == time_column) {
    col.quantity = Quantity::kTime;
    return col;
  }
  // Suffix forms without unit: `<src>_imu_new` and `<src>_ref_q<w|x|y|z>`.
  constexpr std::string_view kImuNew = "_imu_new";
  if (name.size() > kImuNew.size() && name.ends_with(kImuNew)) {
    col.quantity = Quantity::kImuNew;
    col.source = std::string(name.substr(0, name.size() - kImuNew.size()));
    return col;
  }
  constexpr std::string_view kRefQ = "_ref_q";
  if (name.size() > kRefQ.size() + 1 &&
      name.substr(name.size() - kRefQ.size() - 1, kRefQ.size()) == kRefQ) {
    const char axis = name.back();
    const std::string_view axes = "wxyz";
    if (axes.find(axis) != std::string_view::npos) {
      col.quantity = Quantity::kRefQ;
      col.source = std::string(name.substr(0, name.size() - kRefQ.size() - 1));
      col.axis = static_cast<int>(axes.find(axis));
      return col;
    }
  }
  // `<src>_<quantity>_<axis>_<unit>`: the rightmost quantity marker wins.
  const QuantityEntry* best = nullptr;
  std::size_t best_pos = 0;
  for (const QuantityEntry& entry : kQuantities) {
    const std::size_t pos = rightmost(name, entry.marker);
    if (pos != std::string_view::npos && (best == nullptr || pos > best_pos)) {
      best = &entry;
      best_pos = pos;
    }
  }
  if (best != nullptr) return parse_marked(name, *best, best_pos, where);
  return col;  // kOther: kept as a reference scalar under its full name
}

}  // namespace kinfuse::csv
