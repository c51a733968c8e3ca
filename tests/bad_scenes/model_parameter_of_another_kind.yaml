# `model.q` belongs to nishimori_ouchi, not to bfs (line 12); the error must name model.q at 12:3 and the allowed fields.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model:
  window: 4
  shift: 1
  beta_erosion: 1.0
  beta_deposition: 1.0
  q: 1
initial:
  kind: flat
  height: 5
