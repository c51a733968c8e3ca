# `update.precision: grain16` (line 8) approximates the binomial sampler; with
# `deposition: per_grain` it has nothing to approximate. The error must name
# it at 8:34 with the allowed combination.
name: bad
seed: 1
steps: 10
lattice: { sites: 64 }
update: { deposition: per_grain, precision: grain16 }
model: { window: 4, shift: 1, beta_erosion: 1.0, beta_deposition: 1.0 }
initial: { kind: flat, height: 3 }
