# Flow-style initial with lo = 9 above hi = 3; the error must name initial.hi at its column inside the braces, 7:34.
name: bad
seed: 1
steps: 10
lattice: { sites: 64 }
model: { window: 4, shift: 1, beta_erosion: 1.0, beta_deposition: 1.0 }
initial: { kind: uniform, lo: 9, hi: 3 }
