// `kinfuse live` and `kinfuse replay` end to end on the loopback (127.0.0.1 only; every process
// and wait bounded): a simulated walk replayed at 4x gives the estimates `kinfuse run` gives, and
// the faults of a network, made by a relay in this test between replay and live, are counted
// while the run goes on.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <regex>
#include <sstream>
#include <thread>

#include "kinfuse/live_datagram.hpp"
#include "kinfuse_udp/udp_socket.hpp"

extern char** environ;

namespace kinfuse::udp {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// `kinfuse ARGS` started in the background, stdout and stderr to files.
struct Process {
  pid_t pid = -1;
  fs::path out, err;
  Process(const std::string& args, const fs::path& dir, const std::string& name)
      : out(dir / (name + ".out")), err(dir / (name + ".err")) {
    const std::string cmd = std::string("exec \"") + KINFUSE_BINARY + "\" " + args + " > \"" +
                            out.string() + "\" 2> \"" + err.string() + "\"";
    const char* argv[] = {"/bin/sh", "-c", cmd.c_str(), nullptr};
    if (posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) {
      pid = -1;
    }
  }
  /// The exit code, or -1 after killing it at the timeout.
  int wait(double timeout_s) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    int status = 0;
    while (std::chrono::steady_clock::now() < until) {
      if (::waitpid(pid, &status, WNOHANG) == pid)
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    return -1;
  }
  std::string stdout_text() const { return slurp(out); }
  std::string stderr_text() const { return slurp(err); }
};

/// Runs `kinfuse ARGS` to its end (bounded); returns its exit code.
int run(const std::string& args, const fs::path& dir, const std::string& name,
        double timeout_s = 120) {
  Process p(args, dir, name);
  return p.wait(timeout_s);
}

std::string free_url() {
  Fd fd = bind_socket(parse_endpoint("udp://127.0.0.1:0"));
  return to_url(local_address(fd.get()));
}

/// A relay on the loopback: receives on its own port, hands each datagram to `policy`, which
/// sends what it wants onward through `forward`. Stops by itself after `timeout_s`.
class Relay {
 public:
  using Forward = std::function<void(const std::vector<std::uint8_t>&)>;
  using Policy = std::function<void(std::vector<std::uint8_t>&, const Forward&)>;
  Relay(const std::string& to, Policy policy, double timeout_s = 60)
      : in_(bind_socket(parse_endpoint("udp://127.0.0.1:0"))),
        out_(connect_socket(parse_endpoint(to))),
        url_(to_url(local_address(in_.get()))),
        policy_(std::move(policy)) {
    thread_ = std::thread([this, timeout_s] { loop(timeout_s); });
  }
  ~Relay() {
    stop_ = true;
    thread_.join();
  }
  const std::string& url() const { return url_; }

 private:
  void loop(double timeout_s) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    std::vector<std::uint8_t> buf(70000);
    const Forward forward = [this](const std::vector<std::uint8_t>& d) {
      (void)::send(out_.get(), d.data(), d.size(), MSG_NOSIGNAL);
    };
    while (!stop_ && std::chrono::steady_clock::now() < until) {
      pollfd p{in_.get(), POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      const ssize_t n = ::recv(in_.get(), buf.data(), buf.size(), MSG_DONTWAIT);
      if (n <= 0) continue;
      std::vector<std::uint8_t> d(buf.begin(), buf.begin() + n);
      policy_(d, forward);
    }
  }
  Fd in_, out_;
  std::string url_;
  Policy policy_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// A CSV as columns of text.
struct Table {
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> rows;
  std::size_t column(const std::string& n) const {
    return std::size_t(std::find(names.begin(), names.end(), n) - names.begin());
  }
};

Table read_csv(const fs::path& p) {
  Table t;
  std::ifstream in(p);
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> v;
    std::stringstream ss(l);
    std::string c;
    while (std::getline(ss, c, ',')) v.push_back(c);
    return v;
  };
  if (std::getline(in, line)) t.names = split(line);
  while (std::getline(in, line)) t.rows.push_back(split(line));
  return t;
}

/// Largest |difference| over every numeric cell of two estimate files; text cells must match.
double max_difference(const Table& a, const Table& b, std::string* why) {
  if (a.names != b.names) {
    *why = "columns differ";
    return INFINITY;
  }
  if (a.rows.size() != b.rows.size()) {
    *why = "rows: " + std::to_string(a.rows.size()) + " vs " + std::to_string(b.rows.size());
    return INFINITY;
  }
  double worst = 0.0;
  for (std::size_t r = 0; r < a.rows.size(); ++r) {
    for (std::size_t c = 0; c < a.names.size(); ++c) {
      const std::string &x = a.rows[r][c], &y = b.rows[r][c];
      char* ex = nullptr;
      char* ey = nullptr;
      const double dx = std::strtod(x.c_str(), &ex), dy = std::strtod(y.c_str(), &ey);
      if (*ex != 0 || *ey != 0 || x.empty()) {
        if (x != y) {
          *why = "row " + std::to_string(r) + " " + a.names[c] + ": " + x + " vs " + y;
          return INFINITY;
        }
        continue;
      }
      if (std::isnan(dx) && std::isnan(dy)) continue;
      worst = std::max(worst, std::fabs(dx - dy));
    }
  }
  return worst;
}

double median_of(const Table& t, const std::string& column) {
  const std::size_t c = t.column(column);
  std::vector<double> v;
  for (const auto& r : t.rows) {
    const double x = std::strtod(r[c].c_str(), nullptr);
    if (std::isfinite(x)) v.push_back(x);
  }
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return v[v.size() / 2];
}

/// A number following `label` in `text` (e.g. "p99 " -> 35), -1 if absent.
double number_after(const std::string& text, const std::string& before,
                    const std::string& after = "") {
  const std::regex re(before + "([0-9.]+)" + after);
  std::smatch m;
  if (!std::regex_search(text, m, re)) return -1;
  return std::stod(m[1].str());
}

/// A simulated walk of `minutes` and its `kinfuse run` estimates, in a fresh directory.
struct Walk {
  fs::path dir, csv, description, reference;
  std::string config = std::string(KINFUSE_SOURCE_DIR) + "/configs/lower_body_7.yaml";
  explicit Walk(const std::string& name, double minutes) {
    dir = fs::path(KINFUSE_TEST_DIR) / name;
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::ostringstream m;
    m << minutes;
    EXPECT_EQ(run("simulate --minutes " + m.str() + " --out \"" + dir.string() + "\"", dir, "sim"),
              0);
    csv = dir / "treadmill_4kmh_seed1.csv";
    description = dir / "treadmill_4kmh_seed1_description.yaml";
    EXPECT_EQ(run("run --config " + config + " --recording \"" + csv.string() + "\" --out \"" +
                      (dir / "run").string() + "\"",
                  dir, "run"),
              0);
    reference = dir / "run_estimates.csv";
  }
  /// Starts `kinfuse live` on `listen` writing PREFIX dir/NAME.
  std::unique_ptr<Process> live(const std::string& listen, const std::string& name,
                                const std::string& extra = "") const {
    auto p = std::make_unique<Process>(
        "live --config " + config + " --description \"" + description.string() + "\" --listen " +
            listen + " --out \"" + (dir / name).string() + "\" --duration 100 " + extra,
        dir, name);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // bound before replay sends
    return p;
  }
  int replay(const std::string& to, const std::string& extra = "",
             const std::string& name = "replay") const {
    return run("replay --recording \"" + csv.string() + "\" --to " + to + " " + extra, dir, name);
  }
};

TEST(LiveCli, OneMinuteWalkReplayedAt4xGivesTheEstimatesOfKinfuseRun) {
  Walk w("equal", 1.0);
  const std::string url = free_url();
  auto live = w.live(url, "live");
  ASSERT_EQ(w.replay(url, "--speed 4"), 0);
  ASSERT_EQ(live->wait(60), 0) << live->stderr_text();
  const std::string summary = live->stdout_text();
  std::string why;
  const double diff =
      max_difference(read_csv(w.reference), read_csv(w.dir / "live_estimates.csv"), &why);
  EXPECT_LE(diff, 1e-6) << why;
  EXPECT_NE(summary.find("6001 samples"), std::string::npos) << summary;
  EXPECT_NE(summary.find("0 lost, 0 duplicated, 0 reordered (used), 0 late"), std::string::npos)
      << summary;
  // Both latencies are reported (from the kernel's receipt, and from the read off the socket);
  // their values depend on the machine's load and are measured by bench/live, not asserted.
  EXPECT_GE(number_after(summary, "latency p50 [0-9]+ us, p99 ", " us"), 0.0) << summary;
  EXPECT_GE(number_after(summary, "from the read: p50 [0-9]+ us, p99 ", " us"), 0.0) << summary;
  EXPECT_GE(number_after(summary, "p99.9 ", " us"), 0.0) << summary;
  EXPECT_GE(number_after(summary, "max ", " us"), 0.0) << summary;
  for (const char* f : {"live.mot", "live.sto", "live_live.yaml", "live_events.csv"}) {
    EXPECT_TRUE(fs::exists(w.dir / f)) << f;
  }
}

TEST(LiveCli, FivePercentLostOnePercentReorderedEndsCountsAndKeepsFlexionMedians) {
  Walk w("lossy", 1.0);
  const std::string url = free_url();
  auto live = w.live(url, "live");
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::uint8_t> held;
  int dropped = 0, reordered = 0;
  {
    Relay relay(url, [&](std::vector<std::uint8_t>& d, const Relay::Forward& fwd) {
      live::Header h;
      const bool samples =
          live::decode_header(d, h) == live::DecodeError::kNone && h.kind == live::Kind::kSamples;
      const double x = u(rng);
      if (samples && x < 0.05) {
        ++dropped;
        return;
      }
      if (samples && held.empty() && x < 0.06) {  // 1 %: swapped with the next one
        held = d;
        ++reordered;
        return;
      }
      fwd(d);
      if (!held.empty()) {
        fwd(held);
        held.clear();
      }
    });
    ASSERT_EQ(w.replay(relay.url(), "--speed 4"), 0);
    ASSERT_EQ(live->wait(60), 0) << live->stderr_text();
  }
  const std::string summary = live->stdout_text();
  const double lost = number_after(summary, "datagrams: ", " lost");
  EXPECT_GT(dropped, 200);
  EXPECT_GT(reordered, 20);
  EXPECT_EQ(lost, dropped) << summary;
  EXPECT_GE(number_after(summary, "duplicated, ", " reordered"), reordered * 0.5) << summary;
  const std::string yaml = slurp(w.dir / "live_live.yaml");
  EXPECT_NE(yaml.find("lost: " + std::to_string(dropped)), std::string::npos) << yaml;
  const Table ref = read_csv(w.reference), got = read_csv(w.dir / "live_estimates.csv");
  for (const char* j : {"r_knee", "l_knee", "r_hip", "l_hip", "r_ankle", "l_ankle"}) {
    const std::string col = std::string(j) + "_est_angle_flex_deg";
    EXPECT_NEAR(median_of(got, col), median_of(ref, col), 0.3) << col;
  }
}

TEST(LiveCli, SensorThatStopsIsMarkedMissingTheChainGoesOnAndItRejoins) {
  Walk w("stop", 0.25);
  const std::string url = free_url();
  // A generous --max-delay: on a loaded machine a sensor's datagram may come more than the
  // default 20 ms after its frame's first one, which would make it late, not stopped.
  auto live = w.live(url, "live", "--max-delay 500");
  {
    // The sensor stops sending: its datagrams are not lost in the network, they are never sent
    // (the relay renumbers the rest, as a bridge of its own would number them).
    std::uint64_t removed = 0;
    Relay relay(url, [&](std::vector<std::uint8_t>& d, const Relay::Forward& fwd) {
      live::Header h;
      if (live::decode_header(d, h) != live::DecodeError::kNone) return;
      if (h.kind == live::Kind::kSamples && h.t >= 5.0 && h.t < 7.0) {
        bool shank = false;  // IMU 1 (r_shank) is silent for two seconds
        live::for_each_block(d, {7, 2, 64, 256}, [&](const live::Block& b) {
          shank = shank || (b.type == live::BlockType::kImu && b.index == 1);
        });
        if (shank) {
          ++removed;
          return;
        }
      }
      const std::uint64_t seq = h.seq - removed;
      for (int k = 0; k < 8; ++k) d[16 + std::size_t(k)] = std::uint8_t(seq >> (8 * k));
      fwd(d);
    });
    ASSERT_EQ(w.replay(relay.url(), "--speed 4 --per-source"), 0);
    ASSERT_EQ(live->wait(60), 0) << live->stderr_text();
  }
  const std::string err = live->stderr_text();
  EXPECT_NE(err.find("source r_shank missing from t = 5.000 s to 7.000 s (rejoined)"),
            std::string::npos)
      << err;
  const std::string yaml = slurp(w.dir / "live_live.yaml");
  EXPECT_NE(yaml.find("\"r_shank\": 200"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("lost: 0"), std::string::npos) << yaml;
  // Frames wait for it only until it has been silent for 0.25 s (25 frames), not all along.
  EXPECT_LE(number_after(yaml, "frames_released_by_deadline: "), 30.0) << yaml;
  const Table ref = read_csv(w.reference), got = read_csv(w.dir / "live_estimates.csv");
  EXPECT_EQ(got.rows.size(), ref.rows.size());  // every frame stepped
  // Before the stop, the same estimates; after it, the right knee is a live estimate again.
  const std::size_t c = ref.column("r_knee_est_angle_flex_deg");
  ASSERT_LT(c, ref.names.size());
  for (std::size_t r = 0; r < 400; ++r) {
    EXPECT_NEAR(std::stod(got.rows[r][c]), std::stod(ref.rows[r][c]), 1e-6) << r;
  }
  double worst = 0.0;
  for (std::size_t r = 1200; r < ref.rows.size(); ++r) {
    worst = std::max(worst, std::fabs(std::stod(got.rows[r][c]) - std::stod(ref.rows[r][c])));
  }
  EXPECT_LT(worst, 10.0);
}

TEST(LiveCli, DuplicatedMalformedAndOversizedDatagramsAreCountedNeverACrash) {
  Walk w("garbage", 0.25);
  const std::string url = free_url();
  auto live = w.live(url, "live");
  int n = 0, duplicated = 0, injected = 0;
  {
    Relay relay(url, [&](std::vector<std::uint8_t>& d, const Relay::Forward& fwd) {
      fwd(d);
      live::Header h;
      if (live::decode_header(d, h) != live::DecodeError::kNone || h.kind != live::Kind::kSamples) {
        return;  // the faults go with samples only (nothing after the end is read)
      }
      ++n;
      if (n % 20 == 0) {
        fwd(d);
        ++duplicated;
      }
      if (n % 50 == 0) {
        fwd(std::vector<std::uint8_t>(7, 0x42));      // truncated
        fwd(std::vector<std::uint8_t>(20000, 0x4B));  // oversized
        auto bad = d;
        bad[4] = 9;  // another version
        fwd(bad);
        injected += 3;
      }
    });
    ASSERT_EQ(w.replay(relay.url(), "--speed 4"), 0);
    ASSERT_EQ(live->wait(60), 0) << live->stderr_text();
  }
  const std::string summary = live->stdout_text(), err = live->stderr_text();
  EXPECT_EQ(number_after(summary, "lost, ", " duplicated"), duplicated) << summary;
  EXPECT_EQ(number_after(summary, "late \\(dropped\\), ", " malformed"), injected / 3 * 2)
      << summary;
  EXPECT_EQ(number_after(summary, "malformed, ", " oversized"), injected / 3) << summary;
  // Logged once per kind.
  for (const char* kind : {"(truncated)", "(oversized)", "(bad version)"}) {
    const auto first = err.find(kind);
    EXPECT_NE(first, std::string::npos) << kind << "\n" << err;
    EXPECT_EQ(err.find(kind, first + 1), std::string::npos) << kind << "\n" << err;
  }
  std::string why;
  EXPECT_LE(max_difference(read_csv(w.reference), read_csv(w.dir / "live_estimates.csv"), &why),
            1e-6)
      << why;
}

TEST(LiveCli, SenderRestartIsCountedAndTimeKeepsIncreasing) {
  Walk w("restart", 0.1);
  const std::string url = free_url();
  auto live = w.live(url, "live");
  ASSERT_EQ(w.replay(url, "--speed 4 --no-end", "first"), 0);
  ASSERT_EQ(w.replay(url, "--speed 4", "second"), 0);
  ASSERT_EQ(live->wait(60), 0) << live->stderr_text();
  const std::string summary = live->stdout_text();
  EXPECT_NE(summary.find("1 sender restarts"), std::string::npos) << summary;
  EXPECT_NE(summary.find("1202 samples"), std::string::npos) << summary;
  const Table got = read_csv(w.dir / "live_estimates.csv");
  ASSERT_EQ(got.rows.size(), 1202u);
  for (std::size_t r = 1; r < got.rows.size(); ++r) {
    ASSERT_GT(std::stod(got.rows[r][0]), std::stod(got.rows[r - 1][0])) << r;
  }
  EXPECT_NEAR(std::stod(got.rows[601][0]), 6.01, 1e-9);  // one spacing after the first run
}

TEST(LiveCli, CtrlCEndsTheRunNormallyAndWritesTheFiles) {
  Walk w("sigint", 0.1);
  const std::string url = free_url();
  auto live = w.live(url, "live");
  ASSERT_EQ(w.replay(url, "--speed 4 --no-end"), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ::kill(live->pid, SIGINT);
  ASSERT_EQ(live->wait(30), 0) << live->stderr_text();
  const std::string summary = live->stdout_text();
  EXPECT_NE(summary.find("601 samples"), std::string::npos) << summary;
  EXPECT_NE(summary.find("(stopped)"), std::string::npos) << summary;
  EXPECT_NE(slurp(w.dir / "live_live.yaml").find("stopped_by: stopped"), std::string::npos);
  std::string why;
  EXPECT_LE(max_difference(read_csv(w.reference), read_csv(w.dir / "live_estimates.csv"), &why),
            1e-6)
      << why;
}

TEST(LiveCli, PublishedFramesReachASubscriberAndATargetNotListeningBlocksNothing) {
  Walk w("publish", 0.1);
  const std::string url = free_url();
  Fd sub = bind_socket(parse_endpoint("udp://127.0.0.1:0"));
  const std::string sub_url = to_url(local_address(sub.get()));
  int estimates = 0, names = 0, ends = 0;
  std::vector<std::string> segs, joints;
  std::atomic<bool> done{false};
  std::thread subscriber([&] {  // reads while live runs (a socket buffer holds few datagrams)
    std::vector<std::uint8_t> buf(live::kMaxDatagram + 1);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!done && std::chrono::steady_clock::now() < until) {
      pollfd p{sub.get(), POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      const ssize_t n = ::recv(sub.get(), buf.data(), buf.size(), MSG_DONTWAIT);
      if (n <= 0) continue;
      const std::span<const std::uint8_t> d(buf.data(), std::size_t(n));
      live::Header h;
      if (live::decode_header(d, h) != live::DecodeError::kNone) continue;
      if (h.kind == live::Kind::kEstimates) {
        live::EstimatesView v;
        if (live::decode_estimates(d, v) == live::DecodeError::kNone && v.segments == 7 &&
            v.joints == 6 && std::fabs(v.orientation(0).norm() - 1.0) < 1e-9) {
          ++estimates;
        }
      } else if (h.kind == live::Kind::kEstimateLayout) {
        if (live::decode_estimate_layout(d, segs, joints) == live::DecodeError::kNone) ++names;
      } else if (h.kind == live::Kind::kEnd) {
        ++ends;
        done = true;
      }
    }
  });
  auto live = w.live(url, "live", "--publish " + free_url() + " --publish " + sub_url);
  EXPECT_EQ(w.replay(url, "--speed 4"), 0);
  const int code = live->wait(60);
  subscriber.join();  // it ends at the end-of-stream datagram (or after 60 s)
  ASSERT_EQ(code, 0) << live->stderr_text();
  EXPECT_EQ(estimates, 601);
  EXPECT_GE(names, 7);
  EXPECT_GE(ends, 1);
  EXPECT_EQ(joints.size(), 6u);
  const std::string yaml = slurp(w.dir / "live_live.yaml");
  // 601 frames, the names 7 times, the end 3 times, to either target; the first has nobody
  // listening, which its host reports (refused) and which blocks nothing.
  EXPECT_NE(yaml.find("sent: 611, refused: 0,"), std::string::npos) << yaml;
  EXPECT_GT(number_after(yaml, "refused: "), 100.0) << yaml;
  EXPECT_NE(live->stdout_text().find("published"), std::string::npos);
}

}  // namespace
}  // namespace kinfuse::udp
