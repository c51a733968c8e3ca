# `transport:` is a BFS setting; nishimori_ouchi has no flowing grains (line 8); the error must name transport at 8:1.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model: { kind: nishimori_ouchi, q: 1, l0: 5, b: 1, d: 0.1 }
transport: { hop: 2 }
initial: { kind: flat, height: 5 }
