// kinfuse live: samples in over UDP, the chain run causally, every frame's orientations and
// joint angles published as they are stepped, and at the end the files `kinfuse run` writes.
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <boost/program_options.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "cli_args.hpp"
#include "commands.hpp"
#include "kinfuse/errors.hpp"
#include "kinfuse_core/atomic_file.hpp"
#include "kinfuse_core/chain.hpp"
#include "kinfuse_core/estimate_writers.hpp"
#include "kinfuse_core/eval/run_checks.hpp"
#include "kinfuse_core/run_assembly.hpp"
#include "kinfuse_udp/udp_driver.hpp"
#include "kinfuse_udp/udp_publisher.hpp"
#include "live_publish.hpp"

namespace kinfuse::cli {
namespace {

namespace po = boost::program_options;
namespace fs = std::filesystem;

void print_help(std::ostream& os, const po::options_description& opts) {
  os << "usage: kinfuse live --config TOPOLOGY --listen udp://HOST:PORT [--publish "
        "udp://HOST:PORT]...\n"
        "                    [--description FILE] [--out PREFIX] [--duration S] [options]\n\n"
        "Receives IMU and insole samples as live datagrams (docs/live.md) on the --listen\n"
        "address, runs the chain causally, publishes every frame's orientations and joint\n"
        "angles to each --publish address as soon as it is stepped, and at the end (the\n"
        "sender's end-of-stream datagram, --duration, or Ctrl-C) writes what `kinfuse run`\n"
        "writes: PREFIX_estimates.csv, PREFIX.mot, PREFIX.sto (and PREFIX_events.csv), plus\n"
        "PREFIX_live.yaml with what the network lost. Addresses are used exactly as given: a\n"
        "numeric address or localhost; 0.0.0.0 listens on every interface, only if you say so.\n"
        "A sender: kinfuse replay --recording FILE --to udp://127.0.0.1:PORT.\n\n"
     << opts << "\nOverrides (--set, repeatable, applied in order):\n"
     << core::override_help();
}

/// SIGINT and SIGTERM end the run cleanly while it lives: blocked, and read through a signalfd
/// the driver polls beside its socket. Restores the signal mask on destruction.
class StopSignals {
 public:
  StopSignals() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    ::sigprocmask(SIG_BLOCK, &set_, &old_);
    fd_ = ::signalfd(-1, &set_, SFD_CLOEXEC | SFD_NONBLOCK);
  }
  ~StopSignals() {
    if (fd_ >= 0) {
      // A signal that ended the run is consumed here: unblocking it would kill the process
      // before what it printed reached standard output.
      signalfd_siginfo info{};
      while (::read(fd_, &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
      }
      ::close(fd_);
    }
    ::sigprocmask(SIG_SETMASK, &old_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  int fd() const { return fd_; }

 private:
  sigset_t set_{}, old_{};
  int fd_ = -1;
};

std::string key_of(const char* reason) {
  std::string k(reason);
  for (char& c : k) {
    if (c == ' ') c = '_';
  }
  return k;
}

/// PREFIX_live.yaml: every count of the run, the publish targets, the latency, the sources'
/// outages.
void write_live_report(const fs::path& path, const udp::UdpDriver& driver,
                       const udp::UdpPublisher& publisher, const LivePublishSink& sink) {
  core::AtomicFile file(path);
  std::FILE* f = file.stream();
  const udp::FrameAssembler& a = driver.assembler();
  const udp::LiveCounters& c = a.counters();
  std::fprintf(f, "# kinfuse live: what the network delivered (docs/live.md)\n");
  std::fprintf(f, "listen: %s\nstopped_by: %s\n", driver.bound_url().c_str(),
               udp::to_string(driver.stop_reason()));
  const std::pair<const char*, std::uint64_t> counts[] = {
      {"frames", c.frames},
      {"incomplete_frames", c.incomplete},
      {"frames_released_by_deadline", c.waited},
      {"datagrams", c.datagrams},
      {"bytes", c.bytes},
      {"samples_datagrams", c.samples},
      {"layout_datagrams", c.layouts},
      {"end_datagrams", c.ends},
      {"lost", c.lost},
      {"duplicated", c.duplicated},
      {"reordered_used", c.reordered},
      {"late_dropped", c.late},
      {"malformed", c.malformed_total()},
      {"before_layout", c.before_layout},
      {"foreign_layout", c.foreign_layout},
      {"sender_restarts", c.restarts},
      {"restarts_rebased", c.rebased},
      {"buffer_overflows", c.overflowed},
  };
  for (const auto& [k, v] : counts) {
    std::fprintf(f, "%s: %llu\n", k, static_cast<unsigned long long>(v));
  }
  std::fprintf(f, "malformed_by_reason:\n");
  for (std::size_t r = 1; r < c.malformed.size(); ++r) {
    std::fprintf(f, "  %s: %llu\n",
                 key_of(live::to_string(static_cast<live::DecodeError>(r))).c_str(),
                 static_cast<unsigned long long>(c.malformed[r]));
  }
  std::fprintf(f, "publish:\n");
  for (const auto& s : publisher.stats()) {
    std::fprintf(f, "  - {url: \"%s\", sent: %llu, refused: %llu, dropped: %llu, failed: %llu}\n",
                 s.url.c_str(), static_cast<unsigned long long>(s.sent),
                 static_cast<unsigned long long>(s.refused),
                 static_cast<unsigned long long>(s.dropped),
                 static_cast<unsigned long long>(s.failed));
  }
  const udp::LatencyHistogram& l = sink.latency();
  std::fprintf(f,
               "latency_us: {frames: %llu, p50: %.0f, p99: %.0f, p99.9: %.0f, max: %.0f}  "
               "# the kernel's receipt of a frame's last datagram to its publication\n",
               static_cast<unsigned long long>(l.count()), l.percentile_us(0.5),
               l.percentile_us(0.99), l.percentile_us(0.999), l.max_us());
  const udp::LatencyHistogram& r = sink.from_read();
  std::fprintf(f,
               "from_read_us: {frames: %llu, p50: %.0f, p99: %.0f, p99.9: %.0f, max: %.0f}  "
               "# the read of that datagram off the socket to the publication\n",
               static_cast<unsigned long long>(r.count()), r.percentile_us(0.5),
               r.percentile_us(0.99), r.percentile_us(0.999), r.max_us());
  std::fprintf(f, "missing_frames:  # per source: frames stepped without it\n");
  for (std::size_t s = 0; s < a.source_count(); ++s) {
    std::fprintf(f, "  \"%s\": %llu\n", a.source_name(s).c_str(),
                 static_cast<unsigned long long>(a.missing()[s]));
  }
  std::fprintf(f, "outages:%s\n", a.outages().empty() ? " []" : "");
  for (const auto& o : a.outages()) {
    std::fprintf(f, "  - {source: \"%s\", from_s: %.6f, to_s: %.6f, rejoined: %s}\n",
                 a.source_name(o.source).c_str(), o.from, o.to, o.rejoined ? "true" : "false");
  }
  file.commit();
}

}  // namespace

int cmd_live(int argc, char** argv) {
  std::string config, description, listen, out;
  std::vector<std::string> publish, overrides, plugin_paths;
  double duration = 0.0, max_delay_ms = 20.0, lag = 0.0;
  bool quiet = false;
  po::options_description opts("options");
  opts.add_options()("help,h", "show this help")(
      "config,c", po::value(&config)->value_name("TOPOLOGY"), "topology file (configs/*.yaml)")(
      "description,d", po::value(&description)->value_name("FILE"),
      "recording description (which source feeds which segment, q_SI, lever arms)")(
      "listen,l", po::value(&listen)->value_name("udp://HOST:PORT"),
      "where the samples arrive (udp://127.0.0.1:PORT; port 0 picks a free one)")(
      "publish,p", po::value(&publish)->value_name("udp://HOST:PORT")->composing(),
      "send every frame's estimates there (repeatable; never blocks)")(
      "out,o", po::value(&out)->value_name("PREFIX"),
      "write the run's files at the end (as kinfuse run, plus PREFIX_live.yaml)")(
      "duration", po::value(&duration)->value_name("S"),
      "stop after S seconds of wall-clock time (default: at the end-of-stream datagram or "
      "Ctrl-C)")("max-delay", po::value(&max_delay_ms)->value_name("MS"),
                 "longest a frame waits for a missing or reordered datagram (default 20 ms)")(
      "lag", po::value(&lag)->value_name("S"),
      "fixed-lag estimation (refused: live runs causally; kinfuse run --lag S on a recording)")(
      "set,s", po::value(&overrides)->value_name("KEY=VALUE")->composing(),
      "override a configuration value (see below)")(
      "plugin-path", po::value(&plugin_paths)->value_name("DIR")->composing(), kPluginPathHelp)(
      "quiet,q", po::bool_switch(&quiet), "no summary line");
  po::variables_map vm;
  const Command command("live", opts, print_help);
  if (const auto exit_code = command.parse(argc, argv, vm)) return *exit_code;
  if (vm.count("lag") != 0) {
    return command.usage_error(
        "--lag: kinfuse live runs the chain causally (every frame is published as soon as it is "
        "stepped); the fixed-lag estimate of a recording is kinfuse run --lag S");
  }
  if (config.empty() || listen.empty()) {
    return command.usage_error("--config and --listen are required");
  }
  if (!(duration >= 0.0)) return command.usage_error("--duration must be >= 0");
  if (!(max_delay_ms >= 0.0 && max_delay_ms <= 10000.0)) {
    return command.usage_error("--max-delay must be between 0 and 10000 ms");
  }

  udp::UdpPublisher publisher(publish);  // bad addresses fail before anything waits
  if (!out.empty()) {
    const fs::path parent = fs::path(out).parent_path();
    if (!parent.empty()) fs::create_directories(parent);
  }
  StopSignals signals;
  udp::UdpDriverOptions options;
  options.duration_s = duration;
  options.stop_fd = signals.fd();
  options.buffer.max_delay_ns = static_cast<std::int64_t>(max_delay_ms * 1e6);
  options.warn = [](const std::string& m) { std::cerr << "kinfuse live: warning: " << m << "\n"; };
  options.listening = [&](const std::string& url) {
    if (!quiet) std::cerr << "kinfuse live: listening on " << url << "\n";
  };
  auto driver = std::make_shared<udp::UdpDriver>(options);
  driver->open(listen);

  core::RunInputs inputs;
  inputs.topology = config;
  inputs.overrides = overrides;
  inputs.recording_name = driver->bound_url();
  if (!description.empty()) inputs.description = fs::path(description);
  inputs.source = driver;
  inputs.plugin_paths.assign(plugin_paths.begin(), plugin_paths.end());
  core::AssembledRun run = core::assemble_run(inputs);
  for (const std::string& note : run.notes) std::cerr << "kinfuse live: note: " << note << "\n";
  if (run.topology.smoothing.mode != core::EstimationMode::kCausal) {  // a stream has no end
    std::cerr << "kinfuse live: note: the topology's mode: "
              << core::to_string(run.topology.smoothing.mode) << " ("
              << run.topology.smoothing_where
              << ") is for a whole recording; kinfuse live estimates causally\n";
  }
  core::Chain& chain = *run.chain;

  std::random_device rd;
  LivePublishSink published(publisher, *driver, static_cast<std::uint32_t>(rd()));
  core::MultiSink sinks;
  sinks.add(published);  // first: publication is what is timed
  std::unique_ptr<core::EstimateOutputs> outputs;
  std::unique_ptr<core::eval::RunChecks> checks;
  SensorDriver* source = driver.get();
  if (!out.empty()) {
    outputs = std::make_unique<core::EstimateOutputs>(out);
    checks = std::make_unique<core::eval::RunChecks>(chain, *driver, *outputs);
    sinks.add(checks->sink());
    source = &checks->driver();
  }
  const core::RunSummary summary = core::run_recording(chain, *source, sinks);
  if (checks) {
    checks->finish(out, std::cerr);
    write_live_report(out + "_live.yaml", *driver, publisher, published);
  }

  const udp::FrameAssembler& a = driver->assembler();
  const udp::LiveCounters& c = a.counters();
  std::size_t shown = 0;
  for (const auto& o : a.outages()) {
    if (++shown > 20) break;
    std::fprintf(stderr, "kinfuse live: source %s missing from t = %.3f s to %.3f s (%s)\n",
                 a.source_name(o.source).c_str(), o.from, o.to,
                 o.rejoined ? "rejoined" : "not back at the end");
  }
  if (!quiet) {
    const udp::PublishStats p = publisher.total();
    const udp::LatencyHistogram& l = published.latency();
    const std::uint64_t oversized =
        c.malformed[static_cast<std::size_t>(live::DecodeError::kOversized)];
    std::printf(
        "%s: %zu samples, %.2f s of recording, %zu root switches, %zu no-load samples (%s); "
        "%llu datagrams: %llu lost, %llu duplicated, %llu reordered (used), %llu late "
        "(dropped), %llu malformed, %llu oversized, %llu sender restarts; %llu frames with a "
        "source missing; published %llu to %zu targets (%llu refused, %llu dropped); latency "
        "p50 %.0f us, p99 %.0f us, p99.9 %.0f us, max %.0f us (from the read: p50 %.0f us, p99 "
        "%.0f us, max %.0f us)",
        driver->bound_url().c_str(), summary.samples, summary.duration_s, summary.root_switches,
        summary.no_load_samples, udp::to_string(driver->stop_reason()),
        static_cast<unsigned long long>(c.datagrams), static_cast<unsigned long long>(c.lost),
        static_cast<unsigned long long>(c.duplicated), static_cast<unsigned long long>(c.reordered),
        static_cast<unsigned long long>(c.late),
        static_cast<unsigned long long>(c.malformed_total() - oversized),
        static_cast<unsigned long long>(oversized), static_cast<unsigned long long>(c.restarts),
        static_cast<unsigned long long>(c.incomplete), static_cast<unsigned long long>(p.sent),
        publisher.stats().size(), static_cast<unsigned long long>(p.refused),
        static_cast<unsigned long long>(p.dropped), l.percentile_us(0.5), l.percentile_us(0.99),
        l.percentile_us(0.999), l.max_us(), published.from_read().percentile_us(0.5),
        published.from_read().percentile_us(0.99), published.from_read().max_us());
    if (!out.empty()) {
      std::printf("; wrote %s_estimates.csv, %s.mot, %s.sto, %s_live.yaml", out.c_str(),
                  out.c_str(), out.c_str(), out.c_str());
    }
    std::printf("\n");
  }
  return 0;
}

}  // namespace kinfuse::cli
