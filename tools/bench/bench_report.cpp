// rehab-bench-report: docs/BENCHMARKS.md and one JSON of every raw figure, from what tools/rig bench ran
// (the files of --in): core.json (Google Benchmark's JSON of rehab-bench-core), hop-<label>-<run>.json
// (rehab-dds-pingpong, tools/bench/hop_cost.sh), compose-*.json (tools/bench/compose.sh), packages.txt
// (dpkg-query of the libraries measured). The plots beside the tables (the calibration's growth, log-log; the
// patients one computer holds) are PNG files in bench/ beside the page, drawn with the report's plotting
// module (tools/report, OpenCV). Every figure of a repeated run is shown as min / median / max over the
// repetitions; nothing is asserted: the goals stand beside the figures for the reader.
//
//   rehab-bench-report --in out/bench --out docs/BENCHMARKS.md --json out/bench/figures.json
#include <sys/utsname.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "rehab/report/plot.hpp"

namespace fs = std::filesystem;
namespace rp = rehab::report;
using nlohmann::json;

namespace {

struct Spread {
  double min = NAN, median = NAN, max = NAN;
};

Spread spread_of(std::vector<double> v) {
  Spread s;
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.max = v.back();
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  return s;
}

std::string num(double v, int precision = 1) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream o;
  o << std::fixed << std::setprecision(precision) << v;
  return o.str();
}

std::string spread_text(const Spread& s, int precision = 1) {
  return num(s.min, precision) + " / " + num(s.median, precision) + " / " + num(s.max, precision);
}

// Where the page's PNG plots go (`dir`) and how the page names them (`link`: relative to the page).
struct PlotPlace {
  fs::path dir;
  std::string link;
};

// Draws `figure` into `place` as `file`; the Markdown that shows it, or a line saying why it is missing.
std::string plot(const rp::Figure& figure, const PlotPlace& place, const std::string& file) {
  try {
    fs::create_directories(place.dir);
    rp::write_png(rp::render(figure).image, (place.dir / file).string());
  } catch (const std::exception& e) {
    return "\n(" + file + " not drawn: " + e.what() + ")\n\n";
  }
  return "\n![" + figure.title + "](" + place.link + "/" + file + ")\n\n";
}

json read_json(const fs::path& p) {
  std::ifstream f(p);
  if (!f) throw std::runtime_error(p.string() + ": cannot be read");
  try {
    return json::parse(f);
  } catch (const json::exception& e) {
    throw std::runtime_error(p.string() + ": not valid JSON (" + e.what() + ")");
  }
}

std::string cpu_model() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

std::string machine_section(const fs::path& in, json& figures) {
  utsname u{};
  uname(&u);
  std::ostringstream md;
  md << "## Machine\n\n"
     << "- CPU: " << cpu_model() << ", " << std::thread::hardware_concurrency() << " cores\n"
     << "- kernel: " << u.sysname << " " << u.release << " (" << u.machine << ")\n"
     << "- compiler: " << __VERSION__ << ", Release build\n";
  figures["machine"] = {{"cpu", cpu_model()},
                        {"cores", std::thread::hardware_concurrency()},
                        {"kernel", std::string(u.release)}};
  std::ifstream pk(in / "packages.txt");
  std::string line;
  std::vector<std::string> packages;
  while (std::getline(pk, line))
    if (!line.empty()) packages.push_back(line);
  if (!packages.empty()) {
    md << "- libraries (Debian packages):";
    for (const auto& p : packages) md << " `" << p << "`";
    md << "\n";
  }
  figures["machine"]["packages"] = packages;
  std::ifstream load("/proc/loadavg");
  std::string avg;
  std::getline(load, avg);
  md << "- load average when the report was written: "
     << avg.substr(0, avg.find(' ', avg.find(' ', avg.find(' ') + 1) + 1))
     << " (a shared machine: compare figures of one run, as ratios)\n\n";
  return md.str();
}

std::string core_section(const json& core, json& figures, const PlotPlace& place) {
  std::ostringstream md;
  // Google Benchmark names: BM_MapperPush/<mode>/<model cycles>/iterations:N; labels carry the mode name.
  std::vector<const json*> push_rows;  // in the program's order: mode by mode
  std::map<long, std::vector<const json*>> calibrate_runs;
  const json* state_bytes = nullptr;
  for (const json& b : core.at("benchmarks")) {
    const std::string name = b.value("run_name", b.value("name", ""));
    if (b.value("run_type", "") == "aggregate") continue;
    if (name.rfind("BM_MapperPush/", 0) == 0) push_rows.push_back(&b);
    if (name.rfind("BM_Calibrate/", 0) == 0) calibrate_runs[std::stol(name.substr(13))].push_back(&b);
    if (name.rfind("BM_MapperStateBytes", 0) == 0) state_bytes = &b;
  }
  md << "## Core: the mapper per sample and per cycle end\n\n"
     << "`rehab-bench-core` (Google Benchmark) pushes the arm of the 32 bundled Bandai walks, one after the "
        "other, through `OnlineMapper`, 200,000 samples per row. A plain push closes no cycle; its time is "
        "the "
        "mean with the clock's own cost taken off. Every heap allocation of the program is counted. Goals: "
        "<= 200 ns per plain push, 0 allocations, <= 50 us per cycle end at p99.\n\n"
     << "| mode, model | plain push (ns) | allocations per plain push | cycle end p50 (us) | p99 (us) | max "
        "(us) "
        "| cycle ends |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (const json* r : push_rows) {
    const std::string label = r->value("label", "");
    md << "| " << label << " | " << num(r->value("plain_push_ns", NAN), 0) << " | "
       << num(r->value("allocs_per_plain_push", NAN), 3) << " | " << num(r->value("cycle_end_p50_us", NAN))
       << " | " << num(r->value("cycle_end_p99_us", NAN)) << " | " << num(r->value("cycle_end_max_us", NAN))
       << " | " << num(r->value("cycle_ends", NAN), 0) << " |\n";
    figures["mapper_push"].push_back({{"label", label},
                                      {"plain_push_ns", r->value("plain_push_ns", NAN)},
                                      {"allocs_per_plain_push", r->value("allocs_per_plain_push", NAN)},
                                      {"cycle_end_p50_us", r->value("cycle_end_p50_us", NAN)},
                                      {"cycle_end_p99_us", r->value("cycle_end_p99_us", NAN)},
                                      {"cycle_end_max_us", r->value("cycle_end_max_us", NAN)}});
  }
  if (state_bytes)
    md << "\nState of one patient stream (the mapper and the buffers it sizes up front, default mode): "
       << num(state_bytes->value("bytes_per_stream", NAN) / 1024.0) << " KiB.\n";
  md << "\n## Calibration at population scale\n\n"
     << "`calibration::calibrate` of a population made from the 32 bundled walks "
        "(`tools/bench/population.hpp`: each trial time-stretched by 0.85-1.15 and, per channel, scaled by "
        "0.9-1.1 and offset by up to 3 deg), one run per repetition. Goal: 10^5 cycles in <= 10 s on one "
        "core, "
        "growth no worse than n log n.\n\n"
     << "| cycles | trials | wall time min / median / max (s) | CPU time min / median / max (s) | per cycle "
        "(ms, median) | growth exponent |\n"
     << "|---:|---:|---:|---:|---:|---:|\n";
  double last_cycles = NAN, last_s = NAN;
  std::vector<double> log_cycles, log_cpu;  // the growth plot: log10 of the cycles and the median CPU time
  for (const auto& [target, runs] : calibrate_runs) {
    std::vector<double> seconds, cpu_seconds;  // the CPU time is the one-core figure on a shared machine
    double cycles = NAN, trials = NAN;
    for (const json* r : runs) {
      const std::string unit = r->value("time_unit", "ns");
      const auto in_s = [&](double t) {
        return unit == "ms" ? t / 1e3 : unit == "us" ? t / 1e6 : unit == "s" ? t : t / 1e9;
      };
      seconds.push_back(in_s(r->value("real_time", NAN)));
      cpu_seconds.push_back(in_s(r->value("cpu_time", NAN)));
      cycles = r->value("cycles", NAN);
      trials = r->value("trials", NAN);
    }
    const Spread s = spread_of(seconds), cpu = spread_of(cpu_seconds);
    const double exponent =
        std::isfinite(last_s) ? std::log(cpu.median / last_s) / std::log(cycles / last_cycles) : NAN;
    md << "| " << num(cycles, 0) << " | " << num(trials, 0) << " | " << spread_text(s, 2) << " | "
       << spread_text(cpu, 2) << " | " << num(1e3 * s.median / cycles, 2) << " | " << num(exponent, 2)
       << " |\n";
    figures["calibration"].push_back({{"cycles", cycles},
                                      {"trials", trials},
                                      {"seconds", seconds},
                                      {"cpu_seconds", cpu_seconds},
                                      {"growth_exponent", exponent}});
    last_cycles = cycles;
    last_s = cpu.median;
    if (cycles > 0 && cpu.median > 0) {
      log_cycles.push_back(std::log10(cycles));
      log_cpu.push_back(std::log10(cpu.median));
    }
  }
  md << "\nThe growth exponent is log(t2/t1)/log(n2/n1) of the CPU times (the wall time of a shared machine "
        "also counts the others' work) between successive rows: 1 is linear, n log n "
        "shows "
        "as slightly above 1, 2 is quadratic.\n";
  if (log_cycles.size() >= 2) {
    // Lines of slope 1 (linear) and n log n through the second row, the first above the fixed costs.
    rp::Panel p;
    p.title = "Calibration time against cycles (log-log)";
    p.x.label = "calibration cycles (log10)";
    p.y.label = "CPU time, median (log10 s)";
    p.series.push_back({"measured", log_cycles, log_cpu, rp::okabe_ito::kBlue, rp::LineStyle::kSolid, 2,
                        rp::Marker::kCircle});
    const std::size_t from = 1;
    std::vector<double> linear, nlogn;
    for (double lx : log_cycles) {
      const double ratio = std::pow(10.0, lx - log_cycles[from]);
      linear.push_back(log_cpu[from] + std::log10(ratio));
      nlogn.push_back(log_cpu[from] + std::log10(ratio * lx / log_cycles[from]));
    }
    p.series.push_back({"linear (from 10^3)", log_cycles, linear, rp::kGrey, rp::LineStyle::kDotted});
    p.series.push_back(
        {"n log n (from 10^3)", log_cycles, nlogn, rp::okabe_ito::kOrange, rp::LineStyle::kDashed});
    p.lines.push_back({true, 1.0, "goal: 10 s at 10^5 cycles", rp::okabe_ito::kVermillion});
    rp::Figure f;
    f.title = "Calibration at population scale";
    f.panels = {p};
    f.footnote = "tools/bench/population.hpp's population, CPU time of one run per repetition (median)";
    f.width = 1200;
    f.height = 800;
    md << plot(f, place, "calibration_growth.png");
  }
  md << "\n";
  return md.str();
}

// cpu-<rate>-<run>.json of tools/bench/component_cpu.sh: per component, CPU per sample over the repetitions.
std::string cpu_section(const fs::path& in, json& figures) {
  std::map<int, std::vector<json>> by_rate;
  for (const auto& e : fs::directory_iterator(in)) {
    const std::string f = e.path().filename().string();
    if (f.rfind("cpu-", 0) == 0 && e.path().extension() == ".json") {
      json j = read_json(e.path());
      by_rate[j.value("rate_hz", 0)].push_back(j);
    }
  }
  if (by_rate.empty()) return "";
  std::ostringstream md;
  md << "## Components: CPU per sample\n\n"
     << "`tools/bench/component_cpu.sh`: the real processes on loopback, the sensor bridge replaying a "
        "bundled "
        "walk in a loop (speed 1: 100 samples/s; speed 10: 1,000), the mapper, the actuator bridge with its "
        "simulated joints (its control tick stays at 100 Hz); user + system CPU from /proc/PID/stat over the "
        "measured window after a 5 s warm-up, and the context switches of all the process's threads. Goal: "
        "<= 30 us of CPU per 100 Hz period per component. Figures: min / median / max over the "
        "repetitions.\n\n"
     << "| component | samples/s | CPU per sample (us) | CPU (% of a core) | context switches per sample |\n"
     << "|---|---:|---:|---:|---:|\n";
  for (const auto& [rate, runs] : by_rate)
    for (const std::string name : {"sensor_bridge", "mapper", "actuator_bridge"}) {
      std::vector<double> us, percent, switches;
      for (const json& j : runs) {
        const json& c = j.at("components").at(name);
        us.push_back(c.value("cpu_us_per_sample", NAN));
        percent.push_back(c.value("cpu_percent", NAN));
        switches.push_back(c.value("switches_per_sample", NAN));
      }
      md << "| " << name << " | " << rate << " | " << spread_text(spread_of(us), 0) << " | "
         << spread_text(spread_of(percent), 1) << " | " << spread_text(spread_of(switches), 1) << " |\n";
      figures["components"][std::to_string(rate)] = runs;
    }
  md << "\n";
  return md.str();
}

// A goal's verdict: "met", or "NOT met" and why (the reason the figures give, written beside the goal).
std::string verdict(bool met, const std::string& why_not) { return met ? "met" : "**NOT met**: " + why_not; }

// cia402-<rate>-<run>.json of tools/bench/cia402_sync.sh: the CiA 402 drives over cannelloni on loopback.
std::string cia402_section(const fs::path& in, json& figures) {
  std::map<int, std::vector<json>> by_rate;
  for (const auto& e : fs::directory_iterator(in)) {
    const std::string f = e.path().filename().string();
    // cia402-100-1.json, not its parts (cia402-100-1.trace.json, .silence.json) nor cia402-drives-100.yaml
    int rate = 0, run = 0;
    char tail[8] = {};
    if (std::sscanf(f.c_str(), "cia402-%d-%d.%7s", &rate, &run, tail) == 3 && std::string(tail) == "json") {
      json j = read_json(e.path());
      by_rate[j.value("rate_hz", 0)].push_back(j);
    }
  }
  if (by_rate.empty()) return "";
  std::ostringstream md;
  md << "## CiA 402 drives: SYNC jitter, setpoint -> RPDO, a silent drive, CPU\n\n"
     << "`tools/bench/cia402_sync.sh`: rehab-actuator-bridge (backend cia402) and the reference drive "
        "(rehab-drive-sim --protocol cia402) over cannelloni on 127.0.0.1, setpoints from rehab-bench-cia402 "
        "(a "
        "ramp the envelope passes unchanged: 0.1 deg/s at 100 Hz, 0.01 at 1 kHz; the bridge and the "
        "setpoints at SCHED_FIFO 10 as root). From the drive's own pcap, stamped when the drive "
        "took "
        "each frame (the drive simulator at SCHED_FIFO 30 as root, standing for a drive's hardware): the "
        "SYNC "
        "period's jitter |interval - period|; setpoint (when the bench's probe, a second reader of the "
        "bridge's "
        "writer, took it) -> the hip's RPDO1 carrying its target in counts; with the knee drive silenced "
        "(--silence knee@6), its last frame -> the first RPDO1 no longer enable operation, in control "
        "periods. "
        "The bridge's user + system CPU from /proc per control period, on backend cia402 and on backend sim "
        "with the same setpoints in the same session. The steady state only: 4 s of the stream left out "
        "(discovery, the soft start). Figures: min / median / max over the repetitions; verdicts on the "
        "median.\n\n"
     << "| rate (Hz) | SYNCs | SYNC jitter p50 (us) | SYNC jitter p99 (us) | SYNC jitter max (us) | "
        "setpoint -> RPDO p50 (ms) | setpoint -> RPDO p99 (ms) | silent drive -> stop, heartbeat (periods) | "
        "silent drive -> stop, TPDO watchdog 2 (periods) | bridge CPU per period, cia402 (us) | bridge CPU "
        "per period, sim (us) |\n"
     << "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  std::ostringstream verdicts;
  for (const auto& [rate, runs] : by_rate) {
    std::vector<double> syncs, j50, j99, jmax, l50, l99, stop, stop_hb, cpu_c, cpu_s;
    for (const json& j : runs) {
      syncs.push_back(j.value("syncs", NAN));
      j50.push_back(j.value("sync_jitter_p50_us", NAN));
      j99.push_back(j.value("sync_jitter_p99_us", NAN));
      jmax.push_back(j.value("sync_jitter_max_us", NAN));
      const json& l = j.at("setpoint_to_rpdo");
      l50.push_back(l.at("p50_us").is_number() ? l.at("p50_us").get<double>() / 1e3 : NAN);
      l99.push_back(l.at("p99_us").is_number() ? l.at("p99_us").get<double>() / 1e3 : NAN);
      stop.push_back(j.contains("silence_to_stop_periods") && j.at("silence_to_stop_periods").is_number()
                         ? j.at("silence_to_stop_periods").get<double>()
                         : NAN);
      stop_hb.push_back(j.contains("silence_to_stop_periods_heartbeat") &&
                                j.at("silence_to_stop_periods_heartbeat").is_number()
                            ? j.at("silence_to_stop_periods_heartbeat").get<double>()
                            : NAN);
      cpu_c.push_back(j.value("bridge_cpu_us_per_period_cia402", NAN));
      cpu_s.push_back(j.value("bridge_cpu_us_per_period_sim", NAN));
    }
    md << "| " << rate << " | " << spread_text(spread_of(syncs), 0) << " | " << spread_text(spread_of(j50), 0)
       << " | " << spread_text(spread_of(j99), 0) << " | " << spread_text(spread_of(jmax), 0) << " | "
       << spread_text(spread_of(l50), 2) << " | " << spread_text(spread_of(l99), 2) << " | "
       << spread_text(spread_of(stop_hb), 1) << " | " << spread_text(spread_of(stop), 1) << " | "
       << spread_text(spread_of(cpu_c), 0) << " | " << spread_text(spread_of(cpu_s), 0) << " |\n";
    const double jitter = spread_of(j99).median, latency = spread_of(l99).median,
                 periods = spread_of(stop).median, cia = spread_of(cpu_c).median,
                 sim = spread_of(cpu_s).median;
    verdicts << "- " << rate << " Hz: SYNC jitter p99 <= 500 us: "
             << verdict(jitter <= 500.0, num(jitter, 0) +
                                             " us: late wake-ups of the drive simulator's receive loop, "
                                             "whose stamps these are, and of the SYNC thread on this "
                                             "virtual machine (the findings below split the two)")
             << "; setpoint -> RPDO p99 <= 1 ms: "
             << verdict(latency <= 1.0,
                        std::isfinite(latency)
                            ? num(latency, 2) +
                                  " ms: a setpoint waits for the bridge's next control step (up to one "
                                  "period), and the step's RPDOs go out with the SYNC half a period later"
                            : std::string("no figure: no setpoint reached the bus unchanged (the bridge "
                                          "stopped before: its log in the bench's output)"))
             << "; silent drive -> stop <= 3 periods, with cia402.tpdo_timeout_periods=2: "
             << verdict(periods <= 3.0, std::isfinite(periods)
                                            ? num(periods, 1) +
                                                  " periods: two SYNCs unanswered, found at the step half a "
                                                  "period after the second, the stop at the next SYNC"
                                            : std::string("no figure (the bridge was not following at the "
                                                          "silence, or did not stop)"))
             << " (with the defaults, the drive heartbeat alone: " << num(spread_of(stop_hb).median, 1)
             << " periods, a 30 ms timeout plus up to one heartbeat period)"
             << "; bridge CPU per period cia402 <= sim: "
             << verdict(cia <= sim, num(cia, 0) + " us against " + num(sim, 0) +
                                        " us: the CAN frames per period (4 RPDOs, the SYNC, 4 TPDOs and the "
                                        "heartbeats, one datagram each) and the SYNC thread's wake-up")
             << "\n";
    figures["cia402"][std::to_string(rate)] = runs;
  }
  md << "\n" << verdicts.str() << "\n";
  return md.str();
}

// compose-cpu-<deployment>-<rate>-<run>.json and compose-hop-<label>-<run>.json of tools/bench/compose.sh:
// the composed rig beside the separate processes, measured in one run; the goals judged from the medians.
std::string compose_section(const fs::path& in, json& figures) {
  std::map<std::pair<std::string, int>, std::vector<json>> cpu;  // (deployment, rate) -> runs
  std::map<std::string, std::vector<json>> hops;                 // label -> runs
  for (const auto& e : fs::directory_iterator(in)) {
    const std::string f = e.path().filename().string();
    if (e.path().extension() != ".json") continue;
    if (f.rfind("compose-cpu-", 0) == 0) {
      json j = read_json(e.path());
      cpu[{j.value("deployment", std::string()), j.value("rate_hz", 0)}].push_back(j);
    } else if (f.rfind("compose-hop-", 0) == 0) {
      json j = read_json(e.path());
      hops[j.value("label", std::string())].push_back(j);
    }
  }
  if (cpu.empty() && hops.empty()) return "";
  std::ostringstream md;
  md << "## Composition: the rig in one process\n\n"
     << "`tools/bench/compose.sh`: in one run, the sensor bridge (a bundled walk in a loop, speed 1: 100 "
        "samples/s; speed 10: 1,000), the mapper and the actuator bridge (simulated joints, its control tick "
        "at 100 Hz) as three processes and as one `rehab-rig` process (each component its own node and "
        "participant; Fast DDS's intra-process delivery between them). User + system CPU per sample of each "
        "process (/proc/PID/stat) over the window after a 5 s warm-up; its threads' voluntary context "
        "switches (wake-ups: a thread slept and was woken) and involuntary ones (preemptions) per sample "
        "(/proc/PID/task/*/status). Goal: <= 30 us of CPU per 100 Hz period per component in the composed "
        "rig (the rig's process / 3). Figures: min / median / max over the repetitions.\n\n"
     << "| deployment | samples/s | process | CPU per sample (us) | per component (us) | wake-ups per sample "
        "| preemptions per sample | threads |\n"
     << "|---|---:|---|---:|---:|---:|---:|---:|\n";
  std::map<int, double> composed_per_component;  // rate -> median
  for (const auto& [key, runs] : cpu) {
    const auto& [deployment, rate] = key;
    std::map<std::string, std::vector<json>> by_process;
    for (const json& j : runs)
      for (const auto& [name, p] : j.at("processes").items()) by_process[name].push_back(p);
    for (const auto& [name, ps] : by_process) {
      std::vector<double> us, per, wake, pre, th;
      const double components = name == "rig" ? 3.0 : 1.0;
      for (const json& p : ps) {
        us.push_back(p.value("cpu_us_per_sample", NAN));
        per.push_back(p.value("cpu_us_per_sample", NAN) / components);
        wake.push_back(p.value("wakeups_per_sample", NAN));
        pre.push_back(p.value("preemptions_per_sample", NAN));
        th.push_back(p.value("threads", NAN));
      }
      if (name == "rig") composed_per_component[rate] = spread_of(per).median;
      md << "| " << deployment << " | " << rate << " | " << name << " | " << spread_text(spread_of(us), 0)
         << " | " << spread_text(spread_of(per), 0) << " | " << spread_text(spread_of(wake), 2) << " | "
         << spread_text(spread_of(pre), 2) << " | " << num(spread_of(th).median, 0) << " |\n";
    }
    figures["composition"]["cpu"][deployment + "-" + std::to_string(rate)] = runs;
  }
  md << "\n";
  if (composed_per_component.count(100))
    md << "Goal <= 30 us per 100 Hz period per component, composed: " << num(composed_per_component[100], 0)
       << " us: " << (composed_per_component[100] <= 30.0 ? "**met**" : "**not met**") << ".\n\n";
  if (!hops.empty()) {
    md << "Latency (`rehab-dds-pingpong` on loopback, 100 Hz): a raw hop between two processes (ping/echo, "
          "one way), within one process (`inprocess`: two participants, as `rehab-rig`'s nodes have; "
          "`inprocess-shared`: one participant), and the pipeline's arm sample -> setpoint round trip "
          "through a `rehab-mapper` process or through the mapper component in the probe's process "
          "(`pipeline-composed`: both hops in-process, the end to end of a composed rig's mapper part).\n\n"
       << "| measurement | p50 (us) | p99 (us) | max (us) | late > 2 ms | lost "
          "|\n|---|---:|---:|---:|---:|---:|\n";
    std::map<std::string, double> p50;
    for (const auto& [label, runs] : hops) {
      std::vector<double> a, b, c, late, lost;
      for (const json& j : runs) {
        const json& l = j.contains("one_way") ? j.at("one_way") : j.at("round_trip");
        a.push_back(l.value("p50_us", NAN));
        b.push_back(l.value("p99_us", NAN));
        c.push_back(l.value("max_us", NAN));
        late.push_back(l.value("late", NAN));
        lost.push_back(l.value("lost", NAN));
      }
      p50[label] = spread_of(a).median;
      md << "| " << label << " | " << spread_text(spread_of(a)) << " | " << spread_text(spread_of(b)) << " | "
         << spread_text(spread_of(c)) << " | " << spread_text(spread_of(late), 0) << " | "
         << spread_text(spread_of(lost), 0) << " |\n";
      figures["composition"]["latency"][label] = runs;
    }
    md << "\n";
    if (p50.count("pipeline-composed") && p50.count("inprocess")) {
      const double e2e = p50["pipeline-composed"], hop = p50["inprocess"];
      md << "Goal: end-to-end p50 within 1.10x the raw in-process hop: " << num(e2e) << " us against "
         << num(hop) << " us, " << num(e2e / hop, 2)
         << "x: " << (e2e <= 1.10 * hop ? "**met**" : "**not met**")
         << " (the path is two hops and the mapper's work: against two raw hops, " << num(e2e / (2 * hop), 2)
         << "x).\n\n";
    }
  }
  return md.str();
}

// memory.json of tools/bench/memory_soak.sh: each component's resident set early and late in a long session.
std::string memory_section(const fs::path& in, json& figures) {
  const fs::path file = in / "memory.json";
  if (!fs::exists(file)) return "";
  const json j = read_json(file);
  figures["memory"] = j;
  std::ostringstream md;
  md << "## Memory over a long session\n\n"
     << "`tools/bench/memory_soak.sh`: the real pipeline on loopback, the sensor bridge replaying a bundled "
        "walk in a loop at x"
     << j.value("speed", 0) << " for " << num(j.value("minutes", NAN), 1) << " min, i.e. "
     << num(j.value("walking_minutes", NAN), 0)
     << " min of walking; the resident set (VmRSS) of each process once a second. After a warm-up (the first "
        "tenth), the median of the next tenth against the median of the last tenth: goal, flat (growth "
        "within allocator noise, a few tens of KiB).\n\n"
     << "| component | RSS early (KiB) | RSS late (KiB) | growth (KiB) | peak (KiB) |\n"
     << "|---|---:|---:|---:|---:|\n";
  for (const std::string name : {"sensor_bridge", "mapper", "actuator_bridge"}) {
    const json& c = j.at("components").at(name);
    md << "| " << name << " | " << c.value("first_kib", 0) << " | " << c.value("last_kib", 0) << " | "
       << c.value("growth_kib", 0) << " | " << c.value("peak_kib", 0) << " |\n";
  }
  md << "\n";
  return md.str();
}

std::string hop_section(const fs::path& in, json& figures) {
  std::map<std::string, std::vector<json>> runs;  // label -> one JSON per repetition
  for (const auto& e : fs::directory_iterator(in)) {
    const std::string f = e.path().filename().string();
    if (f.rfind("hop-", 0) == 0 && e.path().extension() == ".json") {
      json j = read_json(e.path());
      runs[j.value("label", f)].push_back(j);
    }
  }
  if (runs.empty()) return "";
  std::ostringstream md;
  md << "## Hop cost: crossing hosts and DDS-Security\n\n"
     << "`tools/bench/hop_cost.sh`: `rehab-dds-pingpong` sends the rig's setpoint message "
        "(sensor_msgs/JointState, two joints) with the sample-stream QoS, and takes half of each round "
        "trip "
        "as the one-way latency of a hop, in one run for every variant: both ends in one network namespace "
        "on loopback, or each end in its own namespace joined by veth pairs to a bridge (two hosts on a "
        "switch, minus the wire), plain or with DDS-Security (authentication, access control, AES-GCM on "
        "every message), and `shm`: both ends on one computer with the `rehab_local` profile (Fast DDS's "
        "shared-memory transport besides UDP loopback; goal: a hop at least 1.3x faster than `loopback`, "
        "p50 / loopback p50 <= 0.77). `cyclone-loopback`: Eclipse Cyclone DDS's own ping-pong (`ddsperf`, "
        "reliable, a 128-byte sample) on loopback in the same run, the other vendor's floor; ddsperf "
        "summarizes its round trips once a second, so its p50 is the median of the seconds' p50s, its p99 "
        "and max the largest of theirs (an upper bound), and late and lost are not known (n/a). Figures: "
        "min / median / max over the repetitions of each run's percentile.\n\n"
     << "| variant | rate (Hz) | p50 (us) | p99 (us) | max (us) | late > 2 ms | lost | p50 / loopback p50 "
        "|\n"
     << "|---|---:|---:|---:|---:|---:|---:|---:|\n";
  // Per label, over its repetitions: the spread of a percentile of `field` ("one_way" or "round_trip").
  const auto stat = [&](const std::string& label, const char* field, const char* percentile) {
    std::vector<double> v;
    for (const json& j : runs[label])
      if (j.contains(field)) v.push_back(j.at(field).value(percentile, NAN));
    return spread_of(v);
  };
  const auto row = [&](const std::string& label, const char* field, double reference_p50) {
    double late = 0, lost = 0, rate = NAN;
    bool counted = true;  // ddsperf's per-second summaries count neither late nor lost samples: n/a
    for (const json& j : runs[label]) {
      counted = counted && j.at(field).contains("late") && j.at(field).contains("lost");
      late += j.at(field).value("late", 0.0);
      lost += j.at(field).value("lost", 0.0);
      rate = j.value("rate_hz", NAN);
    }
    const Spread s50 = stat(label, field, "p50_us");
    md << "| " << label << " | " << num(rate, 0) << " | " << spread_text(s50) << " | "
       << spread_text(stat(label, field, "p99_us")) << " | " << spread_text(stat(label, field, "max_us"))
       << " | " << (counted ? num(late, 0) : "n/a") << " | " << (counted ? num(lost, 0) : "n/a") << " | "
       << num(s50.median / reference_p50, 2) << " |\n";
    figures["hop"][label] = runs[label];
  };
  const double loopback_p50 = stat("loopback", "one_way", "p50_us").median;
  for (const std::string label :
       {"loopback", "cyclone-loopback", "shm", "hosts", "loopback-secure", "hosts-secure"})
    if (runs.count(label)) row(label, "one_way", loopback_p50);
  if (runs.count("pipeline-loopback") || runs.count("pipeline-shm") || runs.count("pipeline-hosts")) {
    md << "\n### The pipeline's hops against raw hops\n\n"
       << "`rehab-dds-pingpong --role pipeline` streams a bundled walk's arm (as the sensor bridge does) to "
          "a "
          "real `rehab-mapper` and times each sample until the mapper's setpoint of the same seq is back: "
          "two "
          "hops plus the mapper's own work (its mapping costs microseconds, the Core table). Goal: p50 <= "
          "1.10 x two raw hops of the same run, p99 < 1 ms at 100 Hz on an idle machine.\n\n"
       << "| variant | rate (Hz) | p50 (us) | p99 (us) | max (us) | late > 2 ms | lost | p50 / (2 x raw hop "
          "p50) "
          "|\n"
       << "|---|---:|---:|---:|---:|---:|---:|---:|\n";
    if (runs.count("pipeline-loopback")) row("pipeline-loopback", "round_trip", 2.0 * loopback_p50);
    if (runs.count("pipeline-shm"))
      row("pipeline-shm", "round_trip", 2.0 * stat("shm", "one_way", "p50_us").median);
    if (runs.count("pipeline-hosts"))
      row("pipeline-hosts", "round_trip", 2.0 * stat("hosts", "one_way", "p50_us").median);
  }
  std::vector<std::pair<double, std::string>> actuator;  // (rate, label) of the actuator-<rate> runs
  for (const auto& [label, js] : runs)
    if (label.rfind("actuator-", 0) == 0) actuator.emplace_back(js.front().value("rate_hz", NAN), label);
  std::sort(actuator.begin(), actuator.end());
  if (!actuator.empty()) {
    md << "\n### The path to the leg: arm sample -> setpoint -> actuator state\n\n"
       << "`rehab-dds-pingpong --role actuator` streams the walk's arm to a real `rehab-mapper` and "
          "`rehab-actuator-bridge` (simulated joints) on loopback and reads the setpoints and the actuator "
          "state. The state carries no setpoint seq (docs/TOPICS.md), so a setpoint is matched to the first "
          "state stamped at or after the probe received it. Hops: arm published -> setpoint received (two "
          "hops and the mapper), setpoint received -> state published (the wait for the bridge's control "
          "tick, 100 Hz at every rate, and its step), state published -> received (one hop), and end to "
          "end. Late > 2 ms, too late > 10 ms, lost: summed over the repetitions; the other figures "
          "min / median / max over them. Headline: end-to-end p50 / (3 x raw hop p50), and the same "
          "without the tick wait (the first and third hops' p50s).\n\n"
       << "| rate (Hz) | hop | p50 (us) | p90 (us) | p99 (us) | p99.9 (us) | max (us) | late | too late | "
          "lost |\n"
       << "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    const double raw = stat("loopback", "one_way", "p50_us").median;
    std::ostringstream headline;
    for (const auto& [rate, label] : actuator) {
      for (const char* part : {"arm_to_setpoint", "setpoint_to_state", "state_hop", "end_to_end"}) {
        double late = 0, too_late = 0, lost = 0;
        for (const json& j : runs[label]) {
          late += j.at(part).value("late", 0.0);
          too_late += j.at(part).value("too_late", 0.0);
          lost += j.at(part).value("lost", 0.0);
        }
        md << "| " << num(rate, 0) << " | " << part;
        for (const char* p : {"p50_us", "p90_us", "p99_us", "p99.9_us", "max_us"})
          md << " | " << spread_text(stat(label, part, p));
        md << " | " << num(late, 0) << " | " << num(too_late, 0) << " | " << num(lost, 0) << " |\n";
      }
      const double e2e = stat(label, "end_to_end", "p50_us").median;
      const double hops =
          stat(label, "arm_to_setpoint", "p50_us").median + stat(label, "state_hop", "p50_us").median;
      headline << "- " << num(rate, 0)
               << " Hz: end to end p50 / (3 x raw hop p50) = " << num(e2e / (3 * raw), 2)
               << "; without the tick wait " << num(hops / (3 * raw), 2) << " (raw hop p50 " << num(raw)
               << " us, the loopback row)\n";
      figures["actuator"][label] = runs[label];
    }
    md << "\n" << headline.str();
  }
  md << "\n";
  return md.str();
}

// tools/bench/scale.sh: per deployment (the mappers as processes, or one rehab-clinic) and number of
// patients, every patient's pipeline latency, the CPU of all the processes and of the mappers alone.
std::string scale_section(const fs::path& in, json& figures, const PlotPlace& place) {
  // deployment -> patients -> one JSON per repetition
  std::map<std::string, std::map<int, std::vector<json>>> runs;
  for (const auto& e : fs::directory_iterator(in)) {
    const std::string f = e.path().filename().string();
    if (f.rfind("scale-", 0) == 0 && e.path().extension() == ".json") {
      json j = read_json(e.path());
      runs[j.value("deployment", std::string("processes"))][j.value("patients", 0)].push_back(j);
    }
  }
  if (runs.empty()) return "";
  std::ostringstream md;
  md << "## Scale: patients on one computer\n\n"
     << "`tools/bench/scale.sh`: N patients at once on this computer, each on its own DDS domain, each a "
        "real `rehab-actuator-bridge` and, in the sensor bridge's place, `rehab-dds-pingpong --role "
        "pipeline` publishing a walk's arm at 100 Hz and timing each sample until its setpoint arrives (as "
        "the actuator bridge receives it); the patients' mappers either as N `rehab-mapper` processes "
        "(`processes`) or as one `rehab-clinic` mapping the N patients (`clinic`, `--deployment clinic`; "
        "docs/COMPONENTS.md \"A clinic server\"). N grows until the computer is saturated. Goal: >= 100 "
        "patients with p99 < 2 ms and nothing lost. The worst patient's p99 and the median patient's p50 "
        "per repetition, then min / median / max over the repetitions; CPU: user + system in % of one core "
        "(the machine has "
     << std::thread::hardware_concurrency()
     << "), of all the processes and of the mappers alone (the N mapper processes or the one clinic "
        "server), with the mappers' threads; the load average at the end of each repetition (the machine "
        "is shared: other work is in it).\n\n"
     << "| deployment | patients | worst p99 (us) | median p50 (us) | late > 2 ms | lost | CPU, all (% of a "
        "core) | CPU, mappers (% of a core) | mappers' threads | load average | held |\n"
     << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|\n";
  struct Curve {
    std::vector<double> n, worst, middle, cpu, mappers_cpu;  // medians over the repetitions
  };
  std::map<std::string, Curve> curves;
  // deployment -> the largest N up to which every N held the goal (a later N that held by luck not counted)
  std::map<std::string, int> most_held;
  for (const auto& [deployment, by_n] : runs) {
    Curve& c = curves[deployment];
    most_held[deployment] = 0;
    bool all_held_so_far = true;
    for (const auto& [n, js] : by_n) {
      std::vector<double> worst, middle, cpu, mappers_cpu, threads;
      double late = 0, lost = 0;
      bool held = true;
      std::string loads;
      for (const json& j : js) {
        std::vector<double> p99, p50;
        for (const json& r : j.at("patient_runs")) {
          const json& t = r.at("round_trip");
          // A percentile is null when nothing arrived.
          const auto at = [&](const char* k) {
            return t.contains(k) && t[k].is_number() ? t[k].get<double>() : NAN;
          };
          p99.push_back(at("p99_us"));
          p50.push_back(at("p50_us"));
          late += t.value("late", 0.0);
          lost += t.value("lost", 0.0);
          held = held && t.value("lost", 0.0) == 0 && at("p99_us") < 2000;
        }
        held = held && j.value("probes_failed", 1) == 0 && static_cast<int>(p99.size()) == n;
        worst.push_back(p99.empty() ? NAN : *std::max_element(p99.begin(), p99.end()));
        middle.push_back(spread_of(p50).median);
        cpu.push_back(j.value("cpu_percent_of_a_core", NAN));
        mappers_cpu.push_back(j.value("mappers_cpu_percent_of_a_core", NAN));
        threads.push_back(j.value("mapper_threads", NAN));
        loads += (loads.empty() ? "" : "; ") + j.value("load_average", std::string("?"));
      }
      const Spread worst_p99 = spread_of(worst), middle_p50 = spread_of(middle), cpu_all = spread_of(cpu),
                   cpu_mappers = spread_of(mappers_cpu), mapper_threads = spread_of(threads);
      c.n.push_back(n);
      c.worst.push_back(worst_p99.median / 1000.0);
      c.middle.push_back(middle_p50.median / 1000.0);
      c.cpu.push_back(cpu_all.median);
      c.mappers_cpu.push_back(cpu_mappers.median);
      all_held_so_far = all_held_so_far && held;
      if (all_held_so_far) most_held[deployment] = n;
      md << "| " << deployment << " | " << n << " | " << spread_text(worst_p99) << " | "
         << spread_text(middle_p50) << " | " << num(late, 0) << " | " << num(lost, 0) << " | "
         << spread_text(cpu_all) << " | " << spread_text(cpu_mappers) << " | "
         << num(mapper_threads.median, 0) << " | " << loads << " | " << (held ? "yes" : "**no**") << " |\n";
      figures["scale"][deployment][std::to_string(n)] = js;
    }
  }
  md << "\n";
  for (const auto& [deployment, n] : most_held)
    md << "Goal >= 100 patients, " << deployment << ": held up to " << n
       << " patients: " << (n >= 100 ? "**met**" : "**not met**") << ".\n";
  md << "\n";
  rp::Panel latency;
  latency.title = "Latency, arm sample to setpoint";
  latency.x.label = "patients";
  latency.y.label = "latency (ms)";
  latency.x.include_zero = latency.y.include_zero = true;
  latency.y.max = 20.0;  // the goal's neighbourhood; a saturated computer's seconds go off the top
  rp::Panel cpu;
  cpu.title = "CPU";
  cpu.x.label = "patients";
  cpu.y.label = "CPU (% of a core)";
  cpu.x.include_zero = cpu.y.include_zero = true;
  for (const auto& [deployment, c] : curves) {
    // Told apart by line and by marker (a legend's short swatch hides a dash).
    const bool clinic = deployment == "clinic";
    const rp::LineStyle style = clinic ? rp::LineStyle::kDashed : rp::LineStyle::kSolid;
    const rp::Marker first = clinic ? rp::Marker::kTriangle : rp::Marker::kCircle;
    const rp::Marker second = clinic ? rp::Marker::kDiamond : rp::Marker::kSquare;
    latency.series.push_back(
        {"worst patient's p99, " + deployment, c.n, c.worst, rp::okabe_ito::kVermillion, style, 2, first});
    latency.series.push_back(
        {"median patient's p50, " + deployment, c.n, c.middle, rp::okabe_ito::kBlue, style, 2, second});
    cpu.series.push_back(
        {"all the processes, " + deployment, c.n, c.cpu, rp::okabe_ito::kBluishGreen, style, 2, first});
    cpu.series.push_back(
        {"the mappers, " + deployment, c.n, c.mappers_cpu, rp::okabe_ito::kReddishPurple, style, 2, second});
  }
  latency.lines.push_back({true, 2.0, "goal: p99 < 2 ms", rp::kGrey});
  cpu.lines.push_back({true, 100.0 * std::thread::hardware_concurrency(), "all the cores", rp::kGrey});
  rp::Figure f;
  f.title = "Patients on one computer";
  f.cols = 2;
  f.panels = {latency, cpu};
  f.footnote =
      "tools/bench/scale.sh: medians over the repetitions; solid: mapper processes, dashed: one "
      "rehab-clinic; latencies above 20 ms off the top; the goal is 100 patients";
  md << plot(f, place, "scale.png");
  return md.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rehab-bench-report: docs/BENCHMARKS.md from the figures of tools/rig bench"};
  std::string in_dir, out_md, out_json;
  app.add_option("--in", in_dir, "folder of the runs' JSON files")->required()->check(CLI::ExistingDirectory);
  app.add_option("--out", out_md, "the Markdown page to write")->required();
  app.add_option("--json", out_json, "every raw figure as one JSON file")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    json figures;
    std::ostringstream md;
    md << "# Benchmarks\n\nWritten by `tools/rig bench` (`tools/rig bench --quick` for the short run CI "
          "makes); "
          "do not edit by hand. What each figure is read against is said beside it; nothing here is asserted "
          "by a test.\n\n";
    md << machine_section(in_dir, figures);
    const fs::path core = fs::path(in_dir) / "core.json";
    // The plots go beside the page, in bench/ (docs/bench/ for docs/BENCHMARKS.md).
    const PlotPlace place{fs::path(out_md).parent_path() / "bench", "bench"};
    if (fs::exists(core)) md << core_section(read_json(core), figures, place);
    md << cpu_section(in_dir, figures);
    md << compose_section(in_dir, figures);
    md << scale_section(in_dir, figures, place);
    md << memory_section(in_dir, figures);
    md << hop_section(in_dir, figures);
    md << cia402_section(in_dir, figures);
    // What the figures mean is written by people, beside the program (tools/bench/findings.md).
    std::ifstream findings(std::string(REHAB_BENCH_FINDINGS));
    if (findings) md << findings.rdbuf();
    std::ofstream(out_md) << md.str();
    std::ofstream jf(out_json);
    jf << figures.dump(1) << "\n";
    if (!jf) throw std::runtime_error(out_json + ": cannot be written");
  } catch (const std::exception& e) {
    std::cerr << "rehab-bench-report: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
