# The Nishimori–Ouchi model (PRL 71, 197, 1993) in integer grains: every
# site sends q grains l0 + b·(h − mean) sites downwind, then creep smooths
# with coefficient d (docs/models.md). The paper's comparison: nearly
# symmetric ripples whose heights are said to grow without bound.
name: nishimori-ouchi
description: "Nishimori–Ouchi saltation and creep on a 100-grain bed (compare with BFS and SCA)"
seed: 21
steps: 20000
lattice: { sites: 1024 }
model: { kind: nishimori_ouchi, q: 1, l0: 20, b: 1, d: 0.1 }
initial: { kind: flat, height: 100, noise: 2 }
observe: { every: 500, quantities: [h_max, roughness, ripples, sigma, wavelength] }
