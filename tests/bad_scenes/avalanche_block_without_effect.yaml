# an `avalanche:` block (line 8) while the BFS effects do not include avalanche; the error must name avalanche at 8:1.
name: bad
seed: 1
steps: 10
lattice:
  sites: 64
model: { window: 4, shift: 1, beta_erosion: 1.0, beta_deposition: 1.0 }
avalanche: { slope: 2 }
initial: { kind: flat, height: 5 }
