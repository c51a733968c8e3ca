# The paper's fig. 9: deposition distances of passive tracers on a flat bed
# whose own processes are switched off, so P_dep = exp(-beta_d) everywhere
# and the decay length is -1/ln(1 - exp(-beta_d)).
name: deposition-length
description: "Fig. 9: tracer deposition distances on a flat frozen bed (beta_d swept by reproduce)"
seed: 9
steps: 2000
lattice: { sites: 512 }
model: { window: 32, shift: 8, beta_erosion: 1.0, beta_deposition: 1.0 }
effects: [transport, tracers]
tracers: { count: 1000, max_distance: 100000 }
initial: { kind: flat, height: 20, noise: 0 }
observe: { every: 500, quantities: [h_max, flowing] }
