# `deposition` is a BFS effect, not one of nishimori_ouchi (line 8); the error must name effects at 8:1 and the allowed effects.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model: { kind: nishimori_ouchi, q: 1, l0: 5, b: 1, d: 0.1 }
effects: [saltation, deposition]
initial: { kind: flat, height: 5 }
