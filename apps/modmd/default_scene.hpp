#pragma once
// The scene `modmd run` runs without arguments: a Lennard-Jones melt of 4000 atoms that
// finishes in a few seconds and writes modmd-default.h5 in the working directory.
namespace modmd::app {
inline constexpr const char* default_scene = R"(# modmd default scene: Lennard-Jones melt (LAMMPS in.lj at 1/8 of the size)
[system]
dimension = 3
seed = 2024

[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [10, 10, 10]
density = 0.8442

[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.44

[neighbours]
plugin = "cell-list"
skin = 0.3

[[force]]
plugin = "lennard-jones"
epsilon = 1.0
sigma = 1.0
cutoff = 2.5

[integrator]
plugin = "velocity-verlet"
dt = 0.005

[[analyzer]]
plugin = "thermo"

[output]
trajectory_every = 500

[run]
steps = 2000
)";
}  // namespace modmd::app
