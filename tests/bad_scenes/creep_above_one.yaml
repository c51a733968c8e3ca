# `model.d: 1.5` (line 11) is outside [0, 1]; the error must name model.d at 11:6.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model:
  kind: nishimori_ouchi
  q: 1
  l0: 5
  d: 1.5
  b: 1
initial: { kind: flat, height: 5 }
