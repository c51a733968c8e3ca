# `model.kind: nishimori` is not a model kind (line 7); the error must name it at 7:16 and list the kinds.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model: { kind: nishimori, q: 1, l0: 5, b: 1, d: 0.1 }
initial: { kind: flat, height: 5 }
