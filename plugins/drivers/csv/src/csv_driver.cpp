#include "kinfuse_csv/csv_driver.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "kinfuse/errors.hpp"

namespace kinfuse::csv {
namespace {

enum class Cell { kValue, kMissing, kBad, kInfinite };

bool is_blank(char c) {
  return c == ' ' || c == '\t';
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

// The text of an error message with every NUL byte written as `\0`, so that a binary or damaged
// file never puts a raw NUL (which ends the message for C tools) into what is printed.
std::string visible(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    if (c == '\0') {
      out += "\\0";
    } else {
      out += c;
    }
  }
  return out;
}

bool blank_line(std::string_view line) {
  return trim(line).empty();
}

// One cell: empty or nan (any case, any sign) = missing; a number as from_chars reads it.
Cell parse_cell(std::string_view text, double& value) {
  text = trim(text);
  if (text.empty()) return Cell::kMissing;
  if (text.front() == '+') {
    text.remove_prefix(1);
    if (text.empty() || text.front() == '-') return Cell::kBad;
  }
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), last, value);
  if (ec != std::errc() || ptr != last) return Cell::kBad;
  if (std::isnan(value)) return Cell::kMissing;
  if (std::isinf(value)) return Cell::kInfinite;
  return Cell::kValue;
}

std::string format_time(double t) {
  std::ostringstream os;
  os.precision(17);
  os << t;
  return os.str();
}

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

}  // namespace

CsvDriver::CsvDriver(const Params& params)
    : time_column_(params.get_string("time_column")),
      description_file_(params.get_string("description_file")) {
  if (time_column_.empty()) {
    throw ParameterError("time_column", "sensor driver csv: parameter 'time_column' is empty");
  }
}

std::vector<ParamSpec> CsvDriver::parameters() {
  return {
      param_string("time_column", "t_s", {}, "name of the time column (seconds)"),
      param_string("description_file", "", {},
                   "recording description YAML this driver carries; empty = none (the run then "
                   "uses <trial>_description.yaml beside the CSV; --description replaces both)"),
  };
}

void CsvDriver::open(const std::string& location) {
  path_ = location;
  opened_ = false;
  have_previous_ = false;
  layout_ = RecordingLayout{};
  columns_.clear();
  slots_.clear();
  quat_scratch_.clear();
  description_.clear();

  reader_.open(location);
  std::string_view header;
  bool terminated = false;
  if (!reader_.next(header, terminated)) {
    throw DataError(path_ + ":1: empty file: no header row");
  }
  if (header.find('\r') != std::string_view::npos) {
    // Nothing but CR ends a line (a trailing CR of CRLF is already removed): the whole file is
    // one "line".
    throw DataError(path_ +
                    ":1: the file uses CR-only (classic Mac) line endings; convert them to LF or "
                    "CRLF (e.g. tr '\\r' '\\n')");
  }
  parse_header(header);
  read_description();
  opened_ = true;
}

void CsvDriver::parse_header(std::string_view header) {
  const std::string where = path_ + ":1";
  if (header.starts_with("\xEF\xBB\xBF")) header.remove_prefix(3);  // UTF-8 byte order mark
  // Split and classify every column.
  std::vector<ColumnName> parsed;
  for (std::size_t start = 0;;) {
    const std::size_t comma = header.find(',', start);
    const std::string_view cell =
        trim(header.substr(start, comma == std::string_view::npos ? header.npos : comma - start));
    if (cell.empty()) {
      throw DataError(where + ": column " + std::to_string(columns_.size() + 1) +
                      " has an empty name");
    }
    const std::string name = visible(cell);  // as quoted in every message about the column
    if (find_name(columns_, name) >= 0) {
      throw DataError(where + ": column '" + name + "' appears more than once");
    }
    columns_.push_back(name);
    parsed.push_back(parse_column_name(name, time_column_, where));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  // Sources, in order of first appearance.
  for (const ColumnName& c : parsed) {
    if (c.quantity == Quantity::kGyr || c.quantity == Quantity::kAcc ||
        c.quantity == Quantity::kMag) {
      add_name(layout_.imu_sources, c.source);
    } else if (c.quantity == Quantity::kForce) {
      add_name(layout_.insole_sources, c.source);
    } else if (c.quantity == Quantity::kRefQ) {
      add_name(layout_.reference_quats, c.source);
    }
  }
  std::vector<ImuColumns> imus(layout_.imu_sources.size());
  std::vector<unsigned> cops(layout_.insole_sources.size(), 0);
  std::vector<unsigned> forces(layout_.insole_sources.size(), 0);
  std::vector<unsigned> quats(layout_.reference_quats.size(), 0);
  bool have_time = false;
  // Slots: where each column's value goes.
  slots_.resize(parsed.size());
  for (std::size_t i = 0; i < parsed.size(); ++i) {
    const ColumnName& c = parsed[i];
    Slot& slot = slots_[i];
    slot.axis = c.axis;
    slot.scale = c.scale;
    const auto column_error = [&](const std::string& why) {
      return DataError(where + ": column '" + columns_[i] + "': " + why);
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
        ImuColumns& imu = imus[static_cast<std::size_t>(slot.index)];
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
        imus[static_cast<std::size_t>(slot.index)].has_new = true;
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
        layout_.reference_scalars.push_back(columns_[i]);
        slot.target = Target::kScalar;
        break;
    }
  }
  if (!have_time) {
    throw DataError(where + ": no time column '" + time_column_ + "' in the header");
  }
  check_sources(imus, cops, quats);
  quat_scratch_.resize(layout_.reference_quats.size());
}

void CsvDriver::check_sources(const std::vector<ImuColumns>& imus,
                              const std::vector<unsigned>& cops,
                              const std::vector<unsigned>& quats) const {
  const std::string where = path_ + ":1";
  for (std::size_t i = 0; i < imus.size(); ++i) {
    const ImuColumns& imu = imus[i];
    const std::pair<const char*, unsigned> quantities[] = {
        {"gyr", imu.gyr}, {"acc", imu.acc}, {"mag", imu.mag}};
    for (const auto& [quantity, mask] : quantities) {
      if (mask != 0 && mask != 0b111u) {
        throw DataError(where + ": IMU source '" + layout_.imu_sources[i] +
                        "' has an incomplete axis set for " + quantity + " (columns for " +
                        axes_text(mask, "xyz") + "; x, y and z are needed)");
      }
    }
  }
  for (std::size_t i = 0; i < cops.size(); ++i) {
    if (cops[i] != 0 && cops[i] != 0b111u) {
      throw DataError(where + ": insole '" + layout_.insole_sources[i] +
                      "' has an incomplete axis set for cop (columns for " +
                      axes_text(cops[i], "xyz") + "; x, y and z are needed)");
    }
  }
  for (std::size_t i = 0; i < quats.size(); ++i) {
    if (quats[i] != 0b1111u) {
      throw DataError(where + ": reference orientation '" + layout_.reference_quats[i] +
                      "' is incomplete (ref_q columns for " + axes_text(quats[i], "wxyz") +
                      "; w, x, y and z are needed)");
    }
  }
}

void CsvDriver::read_description() {
  // Only the file named by the parameter: the file beside the recording is found by the host's
  // run assembly (one rule for every driver, core/src/run/run_assembly.cpp).
  namespace fs = std::filesystem;
  if (description_file_.empty()) return;
  const fs::path file = description_file_;
  if (!fs::exists(file)) {
    throw DataError(description_file_ +
                    ": recording description file not found (parameter "
                    "'description_file')");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw DataError(file.string() + ": cannot read the recording description");
  std::ostringstream text;
  text << in.rdbuf();
  description_ = text.str();
}

void CsvDriver::fail_line(const std::string& why) const {
  throw DataError(path_ + ":" + std::to_string(reader_.line_number()) + ": " + visible(why));
}

void CsvDriver::fail_cell(std::size_t column, const std::string& why) const {
  fail_line("column '" + columns_[column] + "' (column " + std::to_string(column + 1) +
            "): " + why);
}

void CsvDriver::reset(Frame& frame) {
  for (ImuSample& imu : frame.imus) imu = ImuSample{};
  for (InsoleSample& insole : frame.insoles) insole = InsoleSample{};
  for (auto& q : quat_scratch_) q.fill(kMissing);
  std::fill(frame.reference_scalars.begin(), frame.reference_scalars.end(), kMissing);
}

void CsvDriver::store(const Slot& slot, double value, Frame& frame, std::size_t column) {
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
      if (value != 0.0 && value != 1.0) fail_cell(column, "imu_new must be 0 or 1");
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

bool CsvDriver::read(Frame& frame) {
  if (!opened_) throw UsageError("sensor driver csv: read() before open()");
  std::string_view line;
  bool terminated = false;
  do {
    if (!reader_.next(line, terminated)) return false;
  } while (blank_line(line));

  if (frame.imus.size() != layout_.imu_sources.size() ||
      frame.insoles.size() != layout_.insole_sources.size() ||
      frame.reference_quats.size() != layout_.reference_quats.size() ||
      frame.reference_scalars.size() != layout_.reference_scalars.size()) {
    frame.resize_for(layout_);  // the host did not size it: once
  }
  const std::size_t cells = static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
  if (cells != slots_.size()) {
    if (!terminated && cells < slots_.size()) {
      fail_line("truncated last line (no newline at the end of the file; " + std::to_string(cells) +
                " of " + std::to_string(slots_.size()) + " cells)");
    }
    fail_line("expected " + std::to_string(slots_.size()) + " cells as in the header, found " +
              std::to_string(cells));
  }
  reset(frame);
  frame.t = kMissing;
  const char* p = line.data();
  const char* const end = line.data() + line.size();
  for (std::size_t column = 0; column < slots_.size(); ++column) {
    const char* comma =
        static_cast<const char*>(std::memchr(p, ',', static_cast<std::size_t>(end - p)));
    const char* stop = comma != nullptr ? comma : end;
    const std::string_view text(p, static_cast<std::size_t>(stop - p));
    double value = kMissing;
    switch (parse_cell(text, value)) {
      case Cell::kValue:
        break;
      case Cell::kMissing:
        value = kMissing;
        break;
      case Cell::kBad:
        fail_cell(column, "not a number: '" + std::string(trim(text)) + "'");
      case Cell::kInfinite:
        fail_cell(column, "infinite value '" + std::string(trim(text)) + "'");
    }
    store(slots_[column], value, frame, column);
    p = comma != nullptr ? comma + 1 : end;
  }
  // Time: finite and strictly increasing.
  if (!std::isfinite(frame.t))
    fail_line("missing or non-finite time in column '" + time_column_ + "'");
  if (have_previous_ && !(frame.t > previous_t_)) {
    fail_line("time " + format_time(frame.t) + " s is not after the previous time " +
              format_time(previous_t_) + " s (line " + std::to_string(previous_line_) +
              "); time must increase strictly");
  }
  previous_t_ = frame.t;
  previous_line_ = reader_.line_number();
  have_previous_ = true;
  // Reference orientations: valid where all four components are present.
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

}  // namespace kinfuse::csv
