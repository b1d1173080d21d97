// The in-memory SensorDriver of the Python module (memory_driver.hpp).
#include "memory_driver.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "kinfuse/errors.hpp"
#include "kinfuse_csv/csv_columns.hpp"

namespace kinfuse::python {
namespace {

int find_name(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

int add_name(std::vector<std::string>& names, const std::string& name) {
  const int found = find_name(names, name);
  if (found >= 0) return found;
  names.push_back(name);
  return static_cast<int>(names.size()) - 1;
}

std::string axes_text(unsigned mask, const char* axes) {
  std::string s;
  for (int i = 0; axes[i] != '\0'; ++i) {
    if ((mask & (1u << i)) != 0) s += (s.empty() ? "" : ", ") + std::string(1, axes[i]);
  }
  return s.empty() ? "none" : s;
}

std::string format_time(double t) {
  std::ostringstream os;
  os.precision(17);
  os << t;
  return os.str();
}

}  // namespace

MemoryDriver::MemoryDriver(std::vector<ColumnView> columns, std::size_t rows,
                           std::string description, std::string name)
    : rows_(rows), description_(std::move(description)), name_(std::move(name)) {
  using csv::Quantity;
  std::vector<csv::ColumnName> parsed;
  for (const ColumnView& c : columns) {
    if (c.name.empty()) {
      throw DataError(name_ + ": column " + std::to_string(names_.size() + 1) +
                      " has an empty name");
    }
    if (find_name(names_, c.name) >= 0) {
      throw DataError(name_ + ": column '" + c.name + "' appears more than once");
    }
    names_.push_back(c.name);
    parsed.push_back(csv::parse_column_name(c.name, "t_s", name_));
  }
  for (const csv::ColumnName& c : parsed) {
    if (c.quantity == Quantity::kGyr || c.quantity == Quantity::kAcc ||
        c.quantity == Quantity::kMag) {
      add_name(layout_.imu_sources, c.source);
    } else if (c.quantity == Quantity::kForce) {
      add_name(layout_.insole_sources, c.source);
    } else if (c.quantity == Quantity::kRefQ) {
      add_name(layout_.reference_quats, c.source);
    }
  }
  struct Axes {
    unsigned gyr = 0, acc = 0, mag = 0;
  };
  std::vector<Axes> imus(layout_.imu_sources.size());
  std::vector<unsigned> cops(layout_.insole_sources.size(), 0);
  std::vector<unsigned> forces(layout_.insole_sources.size(), 0);
  std::vector<unsigned> quats(layout_.reference_quats.size(), 0);
  bool have_time = false;
  slots_.resize(parsed.size());
  for (std::size_t i = 0; i < parsed.size(); ++i) {
    const csv::ColumnName& c = parsed[i];
    Slot& slot = slots_[i];
    slot.data = columns[i].data;
    slot.axis = c.axis;
    slot.scale = c.scale;
    slot.column = i;
    const auto column_error = [&](const std::string& why) {
      return DataError(name_ + ": column '" + names_[i] + "': " + why);
    };
    switch (c.quantity) {
      case Quantity::kTime:
        slot.target = Target::kTime;
        have_time = true;
        break;
      case Quantity::kGyr:
      case Quantity::kAcc:
      case Quantity::kMag: {
        slot.index = find_name(layout_.imu_sources, c.source);
        Axes& imu = imus[static_cast<std::size_t>(slot.index)];
        unsigned& mask = c.quantity == Quantity::kGyr   ? imu.gyr
                         : c.quantity == Quantity::kAcc ? imu.acc
                                                        : imu.mag;
        if ((mask & (1u << c.axis)) != 0) {
          throw column_error("a second column for the same IMU quantity and axis");
        }
        mask |= 1u << c.axis;
        slot.target = c.quantity == Quantity::kGyr   ? Target::kGyr
                      : c.quantity == Quantity::kAcc ? Target::kAcc
                                                     : Target::kMag;
        break;
      }
      case Quantity::kImuNew:
        slot.index = find_name(layout_.imu_sources, c.source);
        if (slot.index < 0) {
          throw column_error("imu_new for source '" + c.source +
                             "', which has no gyr, acc or mag columns");
        }
        slot.target = Target::kImuNew;
        break;
      case Quantity::kForce:
        slot.index = find_name(layout_.insole_sources, c.source);
        if (forces[static_cast<std::size_t>(slot.index)]++ != 0) {
          throw column_error("a second force column for insole '" + c.source + "'");
        }
        slot.target = Target::kForce;
        break;
      case Quantity::kCop: {
        slot.index = find_name(layout_.insole_sources, c.source);
        if (slot.index < 0) {
          throw column_error("centre of pressure for source '" + c.source +
                             "', which has no force column (" + c.source + "_force_n)");
        }
        unsigned& mask = cops[static_cast<std::size_t>(slot.index)];
        if ((mask & (1u << c.axis)) != 0) throw column_error("a second cop column, same axis");
        mask |= 1u << c.axis;
        slot.target = Target::kCop;
        break;
      }
      case Quantity::kRefQ: {
        slot.index = find_name(layout_.reference_quats, c.source);
        unsigned& mask = quats[static_cast<std::size_t>(slot.index)];
        if ((mask & (1u << c.axis)) != 0) throw column_error("a second ref_q column, same axis");
        mask |= 1u << c.axis;
        slot.target = Target::kRefQ;
        break;
      }
      case Quantity::kRefPos:
      case Quantity::kRefAngle:
      case Quantity::kOther:
        slot.index = static_cast<int>(layout_.reference_scalars.size());
        layout_.reference_scalars.push_back(names_[i]);
        slot.target = Target::kScalar;
        break;
    }
  }
  if (!have_time) throw DataError(name_ + ": no time column 't_s'");
  for (std::size_t i = 0; i < imus.size(); ++i) {
    const std::pair<const char*, unsigned> quantities[] = {
        {"gyr", imus[i].gyr}, {"acc", imus[i].acc}, {"mag", imus[i].mag}};
    for (const auto& [quantity, mask] : quantities) {
      if (mask != 0 && mask != 0b111u) {
        throw DataError(name_ + ": IMU source '" + layout_.imu_sources[i] +
                        "' has an incomplete axis set for " + quantity + " (columns for " +
                        axes_text(mask, "xyz") + "; x, y and z are needed)");
      }
    }
  }
  for (std::size_t i = 0; i < cops.size(); ++i) {
    if (cops[i] != 0 && cops[i] != 0b111u) {
      throw DataError(name_ + ": insole '" + layout_.insole_sources[i] +
                      "' has an incomplete axis set for cop (columns for " +
                      axes_text(cops[i], "xyz") + "; x, y and z are needed)");
    }
  }
  for (std::size_t i = 0; i < quats.size(); ++i) {
    if (quats[i] != 0b1111u) {
      throw DataError(name_ + ": reference orientation '" + layout_.reference_quats[i] +
                      "' is incomplete (ref_q columns for " + axes_text(quats[i], "wxyz") +
                      "; w, x, y and z are needed)");
    }
  }
  quat_scratch_.resize(layout_.reference_quats.size());
}

void MemoryDriver::open(const std::string& location) {
  (void)location;
  next_ = 0;
}

void MemoryDriver::fail_row(std::size_t row, const std::string& why) const {
  throw DataError(name_ + ": row " + std::to_string(row) + ": " + why);
}

bool MemoryDriver::read(Frame& frame) {
  if (next_ >= rows_) return false;
  const std::size_t row = next_++;
  if (frame.imus.size() != layout_.imu_sources.size() ||
      frame.insoles.size() != layout_.insole_sources.size() ||
      frame.reference_quats.size() != layout_.reference_quats.size() ||
      frame.reference_scalars.size() != layout_.reference_scalars.size()) {
    frame.resize_for(layout_);  // the host did not size it: once
  }
  for (ImuSample& imu : frame.imus) imu = ImuSample{};
  for (InsoleSample& insole : frame.insoles) insole = InsoleSample{};
  for (auto& q : quat_scratch_) q.fill(kMissing);
  std::fill(frame.reference_scalars.begin(), frame.reference_scalars.end(), kMissing);
  frame.t = kMissing;
  for (const Slot& slot : slots_) {
    const double value = slot.data[row];
    if (std::isinf(value)) {
      fail_row(row, "column '" + names_[slot.column] + "': infinite value");
    }
    const auto index = static_cast<std::size_t>(slot.index);
    switch (slot.target) {
      case Target::kTime:
        frame.t = value;
        break;
      case Target::kGyr:
        frame.imus[index].gyr[slot.axis] = value * slot.scale;
        break;
      case Target::kAcc:
        frame.imus[index].acc[slot.axis] = value * slot.scale;
        break;
      case Target::kMag:
        frame.imus[index].mag[slot.axis] = value * slot.scale;
        break;
      case Target::kImuNew:
        if (std::isnan(value)) break;  // unknown: keep the default (fresh)
        if (value != 0.0 && value != 1.0) {
          fail_row(row, "column '" + names_[slot.column] + "': imu_new must be 0 or 1");
        }
        frame.imus[index].fresh = value == 1.0;
        break;
      case Target::kForce:
        frame.insoles[index].force = value * slot.scale;
        break;
      case Target::kCop:
        frame.insoles[index].cop[slot.axis] = value * slot.scale;
        break;
      case Target::kRefQ:
        quat_scratch_[index][static_cast<std::size_t>(slot.axis)] = value;
        break;
      case Target::kScalar:
        frame.reference_scalars[index] = value * slot.scale;
        break;
    }
  }
  if (!std::isfinite(frame.t)) fail_row(row, "missing or non-finite time in column 't_s'");
  if (row > 0 && !(frame.t > previous_t_)) {
    fail_row(row, "time " + format_time(frame.t) + " s is not after the previous time " +
                      format_time(previous_t_) + " s (row " + std::to_string(row - 1) +
                      "); time must increase strictly");
  }
  previous_t_ = frame.t;
  for (std::size_t i = 0; i < quat_scratch_.size(); ++i) {
    const auto& c = quat_scratch_[i];
    ReferenceOrientation& ref = frame.reference_quats[i];
    const Quat q(c[0], c[1], c[2], c[3]);
    const double norm = q.norm();
    ref.valid = std::isfinite(norm) && norm > 1e-9;
    ref.q = ref.valid ? q.normalized() : Quat::Identity();
  }
  return true;
}

}  // namespace kinfuse::python
