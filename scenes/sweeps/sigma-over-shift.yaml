# σ_as over the shift: 5 shifts × 200 seeds = 1000 tasks on the fig. 8 bed.
# Each task keeps its mean σ and h_max over t ≥ 2000 (the plateau).
#   ripples sweep plan scenes/sweeps/sigma-over-shift.yaml --out out/sigma-sweep
#   ripples sweep run out/sigma-sweep        (or GNU parallel, or Slurm)
#   ripples sweep merge out/sigma-sweep
name: sigma-over-shift
scene: sigma-evolution
axes:
  model.shift: [2, 4, 8, 12, 16]
seeds: { from: 1, count: 200 }
keep:
  quantities: [sigma, h_max]
  every: 100
  from_step: 2000
