# kind sca with effects lacking `avalanche` (line 8); the error must name effects at 8:1.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model: { kind: sca, q: 1, l0: 5, b: 1, d: 0.1 }
effects: [saltation, creep]
avalanche: { slope: 2 }
initial: { kind: flat, height: 5 }
