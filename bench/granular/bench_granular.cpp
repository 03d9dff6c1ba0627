// bench_granular: runs a scene as `modmd run` does (Simulation<3>) and prints the cost per step
// over a timed window after a warm-up, the pair count of the neighbour list and the bridges.
//   bench_granular SCENE [--set key=value ...] [--warmup STEPS] [--lammps-data FILE]
// The window is timed (wall and process CPU time) between the analyzer samples at step `warmup` and at the last step (the
// scene's analyzer must sample both; its `every` divides them). With --lammps-data the
// initialised configuration (positions, velocities, radii, box) is written as a LAMMPS data file
// for atom_style sphere (masses 1: density 3 / (4 pi R^3)) and nothing is run.
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <modmd/wait_policy.hpp>
#include <modmd/scene.hpp>
#include <modmd/simulation.hpp>
#include <numbers>
#include <string>
#include <vector>

using namespace modmd;
using Clock = std::chrono::steady_clock;

static double cpu_seconds() {  // CPU time of the process: robust against a loaded machine
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

int main(int argc, char** argv) {
  modmd::choose_wait_policy(argv);
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_granular SCENE [--set k=v ...] [--warmup N] [--lammps-data FILE]\n");
    return 2;
  }
  std::vector<std::string> ov;
  std::string data;
  std::uint64_t warmup = 0;
  for (int a = 2; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--set") && a + 1 < argc) ov.emplace_back(argv[++a]);
    else if (!std::strcmp(argv[a], "--warmup") && a + 1 < argc) warmup = std::stoull(argv[++a]);
    else if (!std::strcmp(argv[a], "--lammps-data") && a + 1 < argc) data = argv[++a];
    else {
      std::fprintf(stderr, "bench_granular: unknown argument %s\n", argv[a]);
      return 2;
    }
  }
  try {
    const Scene sc = load_scene_file(argv[1], ov);
    Simulation<3> sim(sc);
    sim.initialize();
    if (!data.empty()) {
      const auto& P = sim.particles();
      const auto& L = sim.box().lengths();
      const bool rad = P.has_field(fields::radius);
      std::ofstream f(data);
      f.precision(17);
      f << "modmd configuration for LAMMPS (bench/granular)\n\n" << P.size() << " atoms\n1 atom types\n\n";
      f << "0 " << L[0] << " xlo xhi\n0 " << L[1] << " ylo yhi\n0 " << L[2] << " zlo zhi\n\nAtoms # sphere\n\n";
      for (std::size_t i = 0; i < P.size(); ++i) {
        const double R = rad ? P.field(fields::radius)[i] : 0.5;
        const double m = 1.0 / P.inv_mass[i];
        Vec<3> x = P.x[i];
        IVec<3> img{};
        sim.box().wrap(x, img);
        f << i + 1 << " 1 " << 2 * R << " " << m / (4.0 / 3.0 * std::numbers::pi * R * R * R) << " " << x[0] << " "
          << x[1] << " " << x[2] << "\n";
      }
      f << "\nVelocities\n\n";
      for (std::size_t i = 0; i < P.size(); ++i)
        f << i + 1 << " " << P.v[i][0] << " " << P.v[i][1] << " " << P.v[i][2] << " 0 0 0\n";
      std::printf("wrote %zu atoms to %s\n", P.size(), data.c_str());
      return 0;
    }
    Clock::time_point t0{}, t1{};
    double c0 = 0, c1 = 0;
    std::uint64_t s0 = 0, s1 = 0;
    double bridges = NAN;
    std::size_t pairs_at_warmup = 0;
    RunOptions opts;
    opts.on_scalar = [&](const std::string& name, std::uint64_t step, double, double v) {
      if (name == "bridges_per_particle") bridges = v;
      if (step == warmup && s0 != step + 1) {
        t0 = Clock::now();
        c0 = cpu_seconds();
        s0 = step + 1;  // marks "seen"
        if (sim.pairs()) pairs_at_warmup = sim.pairs()->pairs();
      }
      if (step > warmup && step != s1) {
        t1 = Clock::now();
        c1 = cpu_seconds();
        s1 = step;
      }
    };
    const RunSummary r = sim.run(opts);
    const double window = std::chrono::duration<double>(t1 - t0).count();
    const double steps = static_cast<double>(s1 - (s0 - 1));
    const std::size_t pairs = sim.pairs() ? sim.pairs()->pairs() : 0;
    std::printf(
        "N %zu steps %llu window %.0f ms_per_step %.4f cpu_ms_per_step %.4f pairs %zu pairs_warmup %zu pairs_per_particle %.3f builds %llu "
        "force_s %.3f neighbour_s %.3f total_s %.3f bridges_per_particle %.4f\n",
        r.particles, static_cast<unsigned long long>(r.steps), steps, 1e3 * window / steps, 1e3 * (c1 - c0) / steps, pairs, pairs_at_warmup,
        static_cast<double>(pairs) / static_cast<double>(r.particles),
        static_cast<unsigned long long>(r.neighbour_builds), r.force_seconds, r.neighbour_seconds, r.seconds, bridges);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_granular: %s\n", e.what());
    return 1;
  }
  return 0;
}
