# `avalanche.slope: 0` (line 9) is below the allowed 1; the error must name it at 9:21.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model: { kind: sca, q: 1, l0: 5, b: 1, d: 0.1 }
effects: [saltation, creep, avalanche]
avalanche: { slope: 0 }
initial: { kind: flat, height: 5 }
