# The conformance kit's cases (docs/conformance.md). Each case is one of the
# base scenes below with `--set` overrides; `ripples conform kit` writes it
# with its initial profile frozen into `initial.csv`, so every replica of
# every implementation starts from the same bed.
#
# Tiers: `exact` cases use no randomness (β_e = 0 with β_d = 10^9, or the
# reverse: every move certain or impossible), so profiles must agree bit for
# bit; `first-step` cases run one step of one process, whose outcome
# distribution is known in closed form; `statistical` cases compare
# observables over time with reference moments from 10^4 replicas.

bases:
  # Ripples form without a single random number: erosion certain wherever
  # there is sand, deposition only where it does not raise the energy.
  deterministic:
    name: deterministic
    seed: 27
    steps: 2000
    lattice: { sites: 512 }
    model: { kind: bfs, window: 32, shift: 8, beta_erosion: 0.0, beta_deposition: 1.0e9 }
    initial: { kind: flat, height: 50, noise: 2 }
    observe: { every: 20, quantities: [h_max] }
    output: { profiles_every: 20 }
  # Short deterministic runs recorded at every step, for the window rules.
  geometry:
    name: geometry
    seed: 28
    steps: 150
    lattice: { sites: 96 }
    model: { kind: bfs, window: 16, shift: 4, beta_erosion: 0.0, beta_deposition: 1.0e9 }
    initial: { kind: flat, height: 20, noise: 2 }
    observe: { every: 1, quantities: [h_max] }
    output: { profiles_every: 1 }
  # One step of one process from a near-flat bed with flowing grains:
  # numerators spread over the range where 0 < P < 1.
  first-step:
    name: first-step
    seed: 29
    steps: 1
    lattice: { sites: 4096 }
    model: { kind: bfs, window: 8, shift: 2, beta_erosion: 1.0, beta_deposition: 1.0 }
    effects: [deposition]
    initial: { kind: flat, height: 12, noise: 2, flowing: 4 }
    observe: { every: 1, quantities: [h_max] }
    output: { profiles_every: 1 }
  # The full stochastic dynamics on a small bed: ripples form within the
  # run (h_max grows from 4 to about 47 grains in 300 steps).
  statistical:
    name: statistical
    seed: 30
    steps: 300
    lattice: { sites: 128 }
    model: { kind: bfs, window: 16, shift: 4, beta_erosion: 1.0, beta_deposition: 1.0 }
    initial: { kind: flat, height: 20, noise: 2 }
    observe: { every: 50, quantities: [h_max, roughness, flowing] }
    output: { profiles_every: 50 }
  # Nishimori–Ouchi saltation with an integer q and no creep uses no
  # randomness; with N a power of two, h̄ and the jump lengths are exact in
  # binary floating point.
  saltation:
    name: saltation
    seed: 31
    steps: 200
    lattice: { sites: 128 }
    model: { kind: nishimori_ouchi, q: 2, l0: 3, b: 0.5, d: 0.0 }
    effects: [saltation]
    initial: { kind: flat, height: 20, noise: 3 }
    observe: { every: 1, quantities: [h_max] }
    output: { profiles_every: 1 }
  # Nishimori–Ouchi with stochastic rounding in saltation and creep.
  nishimori-ouchi:
    name: nishimori-ouchi
    seed: 32
    steps: 400
    lattice: { sites: 128 }
    model: { kind: nishimori_ouchi, q: 1.5, l0: 6, b: 0.5, d: 0.3 }
    initial: { kind: flat, height: 20, noise: 2 }
    observe: { every: 100, quantities: [h_max, roughness] }
    output: { profiles_every: 100 }

cases:
  # Exact tier: the three deterministic orders on the 2000-step bed.
  - name: exact-synchronous
    tier: exact
    base: deterministic
    pins: the synchronous order (deposition from start-of-step heights, erosion after it), the window's place and width, the shift's direction, the ½ terms, transport, periodicity
  - name: exact-ascending
    tier: exact
    base: deterministic
    set: [update.order=ascending]
    pins: the ascending sweep (changes visible to later sites, a site's deposits before its erosion)
  - name: exact-descending
    tier: exact
    base: deterministic
    set: [update.order=descending]
    pins: the descending sweep
  - name: exact-per-grain
    tier: exact
    base: deterministic
    set: [update.deposition=per_grain]
    pins: the per-grain sampler (a site's own deposits raise its k_dep before the next grain)
  - name: exact-per-grain-ascending
    tier: exact
    base: deterministic
    set: [update.order=ascending, update.deposition=per_grain]
    pins: the per-grain sampler in a sweep
  - name: exact-certain-deposition
    tier: exact
    base: deterministic
    set: [model.beta_erosion=1.0e9, model.beta_deposition=0.0]
    pins: the other deterministic regime (every flowing grain deposits; erosion only where k_er <= 0)
  - name: exact-certain-deposition-descending
    tier: exact
    base: deterministic
    set: [model.beta_erosion=1.0e9, model.beta_deposition=0.0, update.order=descending]
    pins: the second regime in a sweep
  # Exact tier: window rules on a short bed, every step recorded.
  - name: exact-odd-window
    tier: exact
    base: geometry
    set: [model.window=15, model.shift=3]
    pins: an odd window (⌊R/2⌋ sites before the shifted centre)
  - name: exact-zero-shift
    tier: exact
    base: geometry
    set: [model.shift=0]
    pins: S = 0 with an even window (i − 8 … i + 7, not centred)
  - name: exact-negative-shift
    tier: exact
    base: geometry
    set: [model.shift=-5]
    pins: a negative shift (the window moves downwind)
  - name: exact-shift-beyond-lattice
    tier: exact
    base: geometry
    set: [model.shift=103]
    pins: only S mod N matters (S = N + 7)
  - name: exact-wide-window
    tier: exact
    base: geometry
    set: [lattice.sites=24, model.window=40, model.shift=2]
    pins: R > N (the window wraps and counts sites with multiplicity)
  - name: exact-bedrock
    tier: exact
    base: geometry
    set: [initial.height=2, initial.noise=2]
    pins: bedrock (a site with h = 0 cannot erode)
  - name: exact-hop
    tier: exact
    base: geometry
    set: [transport.hop=3]
    pins: transport by hop > 1
  - name: exact-hop-beyond-lattice
    tier: exact
    base: geometry
    set: [transport.hop=98, update.order=ascending]
    pins: hop taken modulo N (98 = N + 2), in a sweep
  - name: exact-saltation
    tier: exact
    base: saltation
    pins: Nishimori–Ouchi saltation (min(h, q) grains, jump ⌊l0 + b(h − h̄) + ½⌋ from start-of-step heights)
  - name: exact-saltation-ascending
    tier: exact
    base: saltation
    set: [update.order=ascending]
    pins: Nishimori–Ouchi saltation in a sweep (h̄ fixed at the step's start)
  - name: exact-avalanche
    tier: exact
    base: saltation
    set: [model.kind=sca, 'effects=[saltation, avalanche]', avalanche.slope=2]
    pins: the avalanche relaxation (first-in-first-out bond queue, ⌈(Δ − T)/2⌉ grains per toppling)
  - name: exact-avalanche-lee
    tier: exact
    base: saltation
    set: [model.kind=sca, 'effects=[saltation, avalanche]', avalanche.slope=2, avalanche.faces=lee]
    pins: avalanches on lee faces only
  # First-step tier: one process, one step, distributions in closed form.
  - name: first-step-deposition
    tier: first-step
    base: first-step
    pins: d_i ~ Binomial(n_i, exp(−β_d k_dep / R)) from start-of-step heights
  - name: first-step-deposition-per-grain
    tier: first-step
    base: first-step
    set: [update.deposition=per_grain]
    pins: the per-grain chain's distribution (P recomputed after each deposit)
  - name: first-step-deposition-ascending
    tier: first-step
    base: first-step
    set: [update.order=ascending]
    pins: deposition against the current heights in an ascending sweep
  - name: first-step-deposition-descending-per-grain
    tier: first-step
    base: first-step
    set: [update.order=descending, update.deposition=per_grain]
    pins: the per-grain chain in a descending sweep
  - name: first-step-erosion
    tier: first-step
    base: first-step
    set: ['effects=[erosion]', initial.height=3, initial.noise=3, initial.flowing=0]
    pins: erosion with probability exp(−β_e k_er / R), none at bedrock
  - name: first-step-erosion-ascending
    tier: first-step
    base: first-step
    set: ['effects=[erosion]', initial.height=3, initial.noise=3, initial.flowing=0, update.order=ascending]
    pins: erosion against the current heights in an ascending sweep
  # Statistical tier: the full dynamics over 300 steps.
  - name: statistical-synchronous
    tier: statistical
    base: statistical
    pins: the stochastic dynamics in the synchronous order (binomial deposition, Bernoulli erosion, their probabilities)
  - name: statistical-ascending
    tier: statistical
    base: statistical
    set: [update.order=ascending]
    pins: the stochastic dynamics in an ascending sweep
  - name: statistical-descending
    tier: statistical
    base: statistical
    set: [update.order=descending]
    pins: the stochastic dynamics in a descending sweep
  - name: statistical-random
    tier: statistical
    base: statistical
    set: [update.order=random]
    pins: the random order (a fresh uniform permutation every step)
  - name: statistical-per-grain
    tier: statistical
    base: statistical
    set: [update.deposition=per_grain]
    pins: the per-grain sampler over time
  - name: statistical-random-per-grain
    tier: statistical
    base: statistical
    set: [update.order=random, update.deposition=per_grain]
    pins: the per-grain sampler in the random order
  - name: statistical-shallow
    tier: statistical
    base: statistical
    set: [initial.height=4]
    pins: a bed whose troughs reach bedrock
  - name: statistical-nishimori-ouchi
    tier: statistical
    base: nishimori-ouchi
    pins: Nishimori–Ouchi with stochastic rounding of q and of the creep flux
  - name: statistical-sca
    tier: statistical
    base: nishimori-ouchi
    set: [model.kind=sca, avalanche.slope=3]
    pins: the SCA-style model (NO plus avalanches)
