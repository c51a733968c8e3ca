# `update.precision: fast` (line 8) is not a precision; the error must name
# the allowed values `exact` and `grain16` at 8:22.
name: bad
seed: 1
steps: 10
lattice: { sites: 64 }
model: { window: 4, shift: 1, beta_erosion: 1.0, beta_deposition: 1.0 }
update: { precision: fast }
initial: { kind: flat, height: 3 }
