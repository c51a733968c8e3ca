# The SCA-style model: Nishimori–Ouchi saltation and creep plus avalanches
# wherever a slope exceeds tan θ_r = 3 grains per site (our rules; the
# original SCA rules were not available to us, see docs/models.md).
name: sca
description: "SCA-style saltation, creep and avalanches (tan θ_r = 3) on a 100-grain bed"
seed: 22
steps: 20000
lattice: { sites: 1024 }
model: { kind: sca, q: 1, l0: 20, b: 1, d: 0.1 }
avalanche: { slope: 3 }
initial: { kind: flat, height: 100, noise: 2 }
observe: { every: 500, quantities: [h_max, roughness, ripples, sigma, repose] }
