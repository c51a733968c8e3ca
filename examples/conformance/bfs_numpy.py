#!/usr/bin/env python3
"""An independent NumPy implementation of the BFS ripple model, for the conformance kit.

Written from the written rules only (README "The model and its conventions",
docs/scenes.md and the paper), never from the reference's source, so that the
kit compares two readings of the rules rather than one program with itself.

Usage:
    python3 bfs_numpy.py CASE SEED OUT
    python3 bfs_numpy.py CASE --seeds 1,2,3 --out-dir DIR
    (either form takes --defect NAME, which plants a deliberate bug)

CASE is a folder holding scene.json (a resolved scene as JSON) and the initial
profile it names. The random numbers come from numpy.random.default_rng(SEED);
they are not the reference's streams, so only the deterministic regime
(every move certain or impossible) can agree bit for bit, and the stochastic
regime agrees in distribution.

Exit status: 0 success, 2 bad input, 3 a scene feature this program does not
implement.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
from dataclasses import dataclass

import numpy as np

EXIT_BAD_INPUT = 2
EXIT_UNSUPPORTED = 3

ORDERS = ("synchronous", "ascending", "descending", "random")
SAMPLERS = ("binomial", "per_grain")
BFS_EFFECTS = ("deposition", "erosion", "transport")
# Effects the rules define for BFS but this program does not implement.
UNSUPPORTED_EFFECTS = ("tracers", "avalanche")
INT64_MAX = 2**63 - 1

# Each defect is one deliberate change of one rule; the kit must catch all of them.
DEFECTS = {
    # The window is shifted downwind: the shift enters as -S instead of S.
    "shift_flipped": "window shift taken as -S",
    # The +R terms (the paper's +1/2) are dropped: k_er = 2Σ - 2R·h, k_dep = 2R·h - 2Σ.
    "no_half": "energy numerators without the +R (the paper's 1/2) terms",
    # The synchronous order is executed as an ascending in-place sweep
    # (each site's deposition and erosion see the changes of the sites before it).
    "sync_as_sweep": "synchronous order run as an ascending sweep",
    # Flowing grains move 2·hop sites per step.
    "hop2": "transport moves 2*hop sites",
    # Erosion runs before deposition: in the synchronous order erosion at every
    # site from the start-of-step heights, then deposition from the heights after
    # erosion; in the sequential orders each visited site erodes, then deposits.
    "erosion_first": "erosion before deposition",
    # The window holds R+1 sites (k = 0 … R, the extra site at the downwind end),
    # while the energies keep R: k_er = 2Σ' - 2R·h + R with Σ' the sum of those
    # R+1 heights (likewise k_dep), and β/R is unchanged.
    "window_wide": "window of R+1 sites, energies still with R",
}


class BadInput(Exception):
    """The case is malformed: exit status 2."""


class Unsupported(Exception):
    """The scene asks for a feature this program does not implement: exit status 3."""


# ---------------------------------------------------------------- scene reading


@dataclass(frozen=True)
class Scene:
    steps: int
    sites: int
    window: int
    shift: int
    beta_erosion: float
    beta_deposition: float
    order: str
    sampler: str
    effects: frozenset
    hop: int
    profiles_every: int | None
    height: np.ndarray
    flowing: np.ndarray


def _section(doc: dict, key: str, allowed: tuple) -> dict:
    """An optional mapping section; null counts as left out. Unknown keys are errors."""
    value = doc.get(key)
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise BadInput(f"scene.json: `{key}` must be a mapping, got {type(value).__name__}")
    unknown = sorted(set(value) - set(allowed))
    if unknown:
        raise BadInput(
            f"scene.json: `{key}`: unknown field(s) {', '.join(unknown)}; "
            f"allowed: {', '.join(allowed)}"
        )
    return value


def _int(where: str, value, lo: int | None = None, hi: int | None = None) -> int:
    # bool is an int subclass in Python; a JSON true is not a number.
    if isinstance(value, bool) or not isinstance(value, int):
        raise BadInput(f"scene.json: `{where}` must be an integer, got {json.dumps(value)}")
    if lo is not None and value < lo or hi is not None and value > hi:
        rng = f"{lo if lo is not None else '-inf'} … {hi if hi is not None else 'inf'}"
        raise BadInput(f"scene.json: `{where}` = {value} is out of range ({rng})")
    return value


def _beta(where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BadInput(f"scene.json: `{where}` must be a number, got {json.dumps(value)}")
    beta = float(value)
    if not math.isfinite(beta) or beta < 0:
        raise BadInput(f"scene.json: `{where}` = {value} must be finite and >= 0")
    return beta


def _choice(where: str, value, allowed: tuple) -> str:
    if value not in allowed:
        raise BadInput(
            f"scene.json: `{where}` = {json.dumps(value)}; allowed values: {', '.join(allowed)}"
        )
    return value


def _require(section: dict, name: str, key: str):
    if key not in section:
        raise BadInput(f"scene.json: `{name}`: missing `{key}`")
    return section[key]


def load_scene(case: str) -> Scene:
    path = os.path.join(case, "scene.json")
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except FileNotFoundError:
        raise BadInput(f"{path}: no such file")
    except (OSError, UnicodeDecodeError) as e:
        raise BadInput(f"{path}: cannot read: {e}")
    except json.JSONDecodeError as e:
        raise BadInput(f"{path}: line {e.lineno}, column {e.colno}: invalid JSON: {e.msg}")
    if not isinstance(doc, dict):
        raise BadInput(f"{path}: the scene must be a JSON object")

    top = (
        "name", "description", "ripples_version", "seed", "steps", "lattice", "model",
        "update", "effects", "transport", "avalanche", "tracers", "initial", "observe", "output",
    )  # fmt: skip
    unknown = sorted(set(doc) - set(top))
    if unknown:
        raise BadInput(
            f"scene.json: unknown field(s) {', '.join(unknown)}; allowed: {', '.join(top)}"
        )

    # Features outside this implementation are reported before any other check,
    # so that the kit can tell "not implemented" from "malformed".
    model_raw = doc.get("model")
    if not isinstance(model_raw, dict):
        raise BadInput("scene.json: `model` is required and must be a mapping")
    kind = model_raw.get("kind", "bfs")
    if kind != "bfs":
        raise Unsupported(f"model.kind {json.dumps(kind)} is not implemented (only bfs)")
    effects_raw = doc.get("effects")
    if effects_raw is None:
        effects_raw = list(BFS_EFFECTS)
    if not isinstance(effects_raw, list):
        raise BadInput("scene.json: `effects` must be a list")
    for e in effects_raw:
        if e in UNSUPPORTED_EFFECTS:
            raise Unsupported(
                f"effect {json.dumps(e)} is not implemented (only {', '.join(BFS_EFFECTS)})"
            )
    for block in UNSUPPORTED_EFFECTS:
        if doc.get(block) is not None:
            raise Unsupported(f"section `{block}` is not implemented")
    update_raw = doc.get("update")
    if isinstance(update_raw, dict) and update_raw.get("precision", "exact") == "grain16":
        raise Unsupported("update.precision grain16 is not implemented (only exact)")
    initial_raw = doc.get("initial")
    if isinstance(initial_raw, dict) and initial_raw.get("kind") not in (None, "file"):
        raise Unsupported(
            f"initial.kind {json.dumps(initial_raw.get('kind'))} is not implemented (only file)"
        )

    steps = _int("steps", _require(doc, "scene", "steps"), 0)
    lattice = _section(doc, "lattice", ("sites",))
    sites = _int("lattice.sites", _require(lattice, "lattice", "sites"), 1, 2**31)
    model = _section(doc, "model", ("kind", "window", "shift", "beta_erosion", "beta_deposition"))
    window = _int("model.window", _require(model, "model", "window"), 1, 2**24)
    shift = _int("model.shift", _require(model, "model", "shift"))
    beta_e = _beta("model.beta_erosion", _require(model, "model", "beta_erosion"))
    beta_d = _beta("model.beta_deposition", _require(model, "model", "beta_deposition"))
    update = _section(doc, "update", ("order", "deposition", "precision"))
    order = _choice("update.order", update.get("order", "synchronous"), ORDERS)
    sampler = _choice("update.deposition", update.get("deposition", "binomial"), SAMPLERS)
    _choice("update.precision", update.get("precision", "exact"), ("exact", "grain16"))
    effects = set()
    for e in effects_raw:
        _choice("effects[]", e, BFS_EFFECTS + UNSUPPORTED_EFFECTS)
        if e in effects:
            raise BadInput(f"scene.json: `effects` lists {e} twice")
        effects.add(e)
    transport = _section(doc, "transport", ("hop",))
    hop = _int("transport.hop", transport.get("hop", 1), 1)
    output = _section(doc, "output", ("profiles_every", "spacetime", "spacetime_every"))
    every = output.get("profiles_every")
    if every is not None:
        every = _int("output.profiles_every", every, 1)
    _section(doc, "observe", ("every", "quantities"))  # observables are not this program's output

    initial = _section(doc, "initial", ("kind", "path", "flowing", "xxh3"))
    _choice("initial.kind", _require(initial, "initial", "kind"), ("file",))
    rel = _require(initial, "initial", "path")
    if not isinstance(rel, str) or not rel:
        raise BadInput("scene.json: `initial.path` must be a non-empty string")
    default_flowing = _int("initial.flowing", initial.get("flowing", 0), 0)
    # initial.xxh3 (the reference's hash of the file) is not checked: NumPy has no xxh3.
    height, flowing = read_profile(os.path.join(case, rel), sites, default_flowing)

    # The integers below stay in int64: |k| <= 2R·h_i + 2Σ + R with Σ <= (⌊R/N⌋+1)·M.
    mass = int(height.sum()) + int(flowing.sum())
    bound = (2 * window + 2 * (window // sites + 1)) * mass + window + 1
    if bound > INT64_MAX:
        raise BadInput(
            f"scene.json: mass {mass} with window {window} on {sites} sites could overflow 64-bit "
            "energy numerators: (2R + 2(R//N + 1))·M + R must be <= 2^63 - 1"
        )
    return Scene(
        steps, sites, window, shift, beta_e, beta_d, order, sampler, frozenset(effects), hop,
        every, height, flowing,
    )  # fmt: skip


def _count(path: str, line: int, column: str, text: str) -> int:
    """A grain count: a non-negative integer, or an integral float such as 2.0."""
    t = text.strip()
    try:
        value = int(t)
    except ValueError:
        try:
            f = float(t)
        except ValueError:
            raise BadInput(f"{path}: line {line}, column {column}: {text!r} is not a number")
        if not math.isfinite(f) or f != int(f):
            raise BadInput(f"{path}: line {line}, column {column}: {text!r} is not an integer")
        value = int(f)
    if value < 0:
        raise BadInput(f"{path}: line {line}, column {column}: {value} is negative")
    if value > INT64_MAX:
        raise BadInput(f"{path}: line {line}, column {column}: {value} does not fit in 64 bits")
    return value


def read_profile(path: str, sites: int, default_flowing: int):
    """The initial profile: a `height` column (and optionally `flowing`), one row per site."""
    try:
        with open(path, encoding="utf-8-sig", newline="") as f:
            text = f.read()
    except OSError as e:
        raise BadInput(f"{path}: cannot read the initial profile: {e}")
    except UnicodeDecodeError as e:
        raise BadInput(f"{path}: not UTF-8 text: {e}")
    numbered = enumerate(csv.reader(io.StringIO(text)), 1)
    rows = [(line, r) for line, r in numbered if any(c.strip() for c in r)]  # blank lines skipped
    if not rows:
        raise BadInput(f"{path}: the initial profile is empty")
    header = [c.strip() for c in rows[0][1]]
    if "height" in header:
        h_col = header.index("height")
        f_col = header.index("flowing") if "flowing" in header else None
        body = rows[1:]
    elif len(header) == 1:  # one bare column of integers
        h_col, f_col, body = 0, None, rows
    else:
        raise BadInput(f"{path}: line 1: no `height` column (columns: {', '.join(header)})")
    if len(body) != sites:
        raise BadInput(f"{path}: {len(body)} data rows, but lattice.sites is {sites}")
    height = np.empty(sites, np.int64)
    flowing = np.full(sites, default_flowing, np.int64)
    for i, (line, row) in enumerate(body):
        if len(row) != len(header):
            raise BadInput(f"{path}: line {line}: {len(row)} fields, the header has {len(header)}")
        height[i] = _count(path, line, "height", row[h_col])
        if f_col is not None:
            flowing[i] = _count(path, line, "flowing", row[f_col])
    return height, flowing


# ---------------------------------------------------------------- the model


class Model:
    """The fixed geometry and constants of one scene (after any planted defect)."""

    def __init__(self, scene: Scene, defect: str | None):
        n = scene.sites
        self.scene = scene
        self.n = n
        self.r = scene.window  # R in the energies
        shift = -scene.shift if defect == "shift_flipped" else scene.shift
        self.length = self.r + 1 if defect == "window_wide" else self.r  # sites summed
        # Window of i: sites i + off + k (mod N), k = 0 … length-1.
        self.off = (-shift - self.r // 2) % n
        # length = q·N + rem: every site counts q times, plus rem sites from i + off.
        self.q, self.rem = divmod(self.length, n)
        # How many times site i lies in its own window: k ≡ -off (mod N), 0 <= k < length.
        c = (-self.off) % n
        self.self_mult = 0 if c >= self.length else (self.length - 1 - c) // n + 1
        self.half = 0 if defect == "no_half" else self.r
        self.b_er = scene.beta_erosion / self.r  # β/R once per scene
        self.b_dep = scene.beta_deposition / self.r
        hop = 2 * scene.hop if defect == "hop2" else scene.hop
        self.hop = hop % n
        self.deposition = "deposition" in scene.effects
        self.erosion = "erosion" in scene.effects
        self.transport = "transport" in scene.effects
        self.erosion_first = defect == "erosion_first"
        order = scene.order
        if defect == "sync_as_sweep" and order == "synchronous":
            order = "ascending"
        self.order = order
        self.per_grain = scene.sampler == "per_grain"
        phases = [p for p, on in ((DEPOSIT, self.deposition), (ERODE, self.erosion)) if on]
        self.phases = tuple(reversed(phases)) if self.erosion_first else tuple(phases)
        self.slide = self._slide() if order in ("ascending", "descending") else None

    def _slide(self):
        """Visit order, and per site the window positions that enter and leave when
        the sweep moves on to it from the previous site, and that previous site for
        the first visit (the sweep wraps around)."""
        n, off, length = self.n, self.off, self.length
        if self.order == "ascending":
            # window(i) = window(i-1) - position i-1+off + position i-1+off+length
            enter = [(i - 1 + off + length) % n for i in range(n)]
            leave = [(i - 1 + off) % n for i in range(n)]
            return range(n), enter, leave, n - 1
        enter = [(i + off) % n for i in range(n)]
        leave = [(i + off + length) % n for i in range(n)]
        return range(n - 1, -1, -1), enter, leave, 0

    # -- window sums

    def window_sums(self, h: np.ndarray) -> np.ndarray:
        """Σ_i for every site, from a prefix sum over the heights repeated twice."""
        n = self.n
        c = np.concatenate(([0], np.cumsum(np.concatenate((h, h)))))
        start = (np.arange(n) + self.off) % n
        partial = c[start + self.rem] - c[start]
        return self.q * int(h.sum()) + partial

    # -- probabilities (vectorised)

    # P = 1 for k <= 0: exp(-0) is exactly 1, and clamping k first keeps exp from overflowing.
    def p_dep(self, h, sigma):
        k = 2 * self.r * h - 2 * sigma + self.half
        return np.exp(-(np.maximum(k, 0) * self.b_dep))

    def p_er(self, h, sigma):
        k = 2 * sigma - 2 * self.r * h + self.half
        return np.exp(-(np.maximum(k, 0) * self.b_er))


def _prob(k: int, b: float) -> float:
    return 1.0 if k <= 0 else math.exp(-(k * b))


# ---------------------------------------------------------------- synchronous order


def sync_deposition(m: Model, h, nf, rng):
    sigma = m.window_sums(h)
    busy = np.flatnonzero(nf)
    if busy.size == 0:
        return
    if not m.per_grain:
        p = m.p_dep(h[busy], sigma[busy])
        d = rng.binomial(nf[busy], p)
    else:
        d = sync_per_grain(m, h[busy], sigma[busy], nf[busy], rng)
    h[busy] += d
    nf[busy] -= d


def sync_per_grain(m: Model, h0, sigma0, tries, rng):
    """Grain-by-grain deposition from the start-of-step heights plus each site's own deposits.

    Between two deposits the probability does not change, so the number of tries
    up to and including the next deposit is geometric; drawing it replaces the run
    of failed Bernoulli tries by one draw with the same distribution.
    """
    d = np.zeros_like(h0)
    left = tries.copy()
    active = np.flatnonzero(left)
    while active.size:
        p = m.p_dep(h0[active] + d[active], sigma0[active] + m.self_mult * d[active])
        live = p > 0
        active, p = active[live], p[live]
        if active.size == 0:
            break
        g = np.ones(active.size, np.int64)
        unsure = p < 1
        if unsure.any():
            g[unsure] = rng.geometric(p[unsure])
        hit = g <= left[active]
        active, g = active[hit], g[hit]
        d[active] += 1
        left[active] -= g
        active = active[left[active] > 0]
    return d


def sync_erosion(m: Model, h, nf, rng):
    sigma = m.window_sums(h)
    p = m.p_er(h, sigma)
    u = rng.random(m.n)
    e = ((h > 0) & (u < p)).astype(np.int64)
    h -= e
    nf += e


# ---------------------------------------------------------------- sequential orders


DEPOSIT, ERODE = 0, 1


def sweep(m: Model, h, nf, rng):
    """One sequential pass: each visited site deposits then erodes (erosion_first: the
    reverse) against the current heights.

    The visited site's Σ is kept current without re-summing its window. Ascending
    and descending slide the previous site's sum on by one site: that sum already
    holds every change made so far, and the sites entering and leaving are read at
    their current heights. The random order adds each change δ at site j to the
    total (the q full turns of every window) and to the partial sums of the `rem`
    sites whose partial window holds j.
    """
    n, q, rem, off, mult = m.n, m.q, m.rem, m.off, m.self_mult
    r2, half, b_dep, b_er = 2 * m.r, m.half, m.b_dep, m.b_er
    sigma0 = m.window_sums(h)
    sliding = m.order != "random"
    if sliding:
        sites, enter, leave, before = m.slide
        w = int(sigma0[before])  # the window sum of the site "visited" before the first
    else:
        # The rules shuffle only the sites holding grains; a bare site without flowing
        # grains does nothing when visited, so shuffling all sites has the same law.
        sites = rng.permutation(n).tolist()
        total = int(h.sum())
        partial = sigma0 - q * total  # NumPy, updated by slices
    u_er = rng.random(n).tolist()
    hl = h.tolist()
    nl = nf.tolist()
    phases = m.phases
    per_grain = m.per_grain
    binomial, geometric, exp = rng.binomial, rng.geometric, math.exp

    for i in sites:
        if sliding:
            w += hl[enter[i]] - hl[leave[i]]
            sig = w
        else:
            sig = q * total + int(partial[i])
        hi = h_before = hl[i]
        ni = nl[i]
        for phase in phases:
            if phase == DEPOSIT:
                if ni == 0:
                    continue
                if not per_grain:
                    p = _prob(r2 * hi - 2 * sig + half, b_dep)
                    d = ni if p == 1.0 else (0 if p == 0.0 else int(binomial(ni, p)))
                else:
                    d, left = 0, ni
                    while left:
                        p = _prob(r2 * (hi + d) - 2 * (sig + mult * d) + half, b_dep)
                        if p == 0.0:
                            break
                        # Tries up to and including the next deposit: one geometric draw
                        # stands for the run of failed Bernoulli tries at a fixed P.
                        g = 1 if p == 1.0 else int(geometric(p))
                        if g > left:
                            break
                        d += 1
                        left -= g
                hi += d
                ni -= d
                sig += mult * d
            elif hi > 0:
                k = 2 * sig - r2 * hi + half
                if k <= 0 or u_er[i] < exp(-(k * b_er)):
                    hi -= 1
                    ni += 1
                    sig -= mult
        delta = hi - h_before  # h + n is conserved at the site, so n changed iff h did
        if delta:
            hl[i] = hi
            nl[i] = ni
            if not sliding:
                total += delta
                if rem:
                    a = (i - off - rem + 1) % n
                    b = a + rem
                    if b <= n:
                        partial[a:b] += delta
                    else:
                        partial[a:] += delta
                        partial[: b - n] += delta
        if sliding:
            w = sig
    h[:] = hl
    nf[:] = nl


# ---------------------------------------------------------------- driver


def step(m: Model, h, nf, rng):
    if m.order == "synchronous":
        phases = [(m.deposition, sync_deposition), (m.erosion, sync_erosion)]
        if m.erosion_first:
            phases.reverse()
        for on, phase in phases:
            if on:
                phase(m, h, nf, rng)
    elif m.phases:
        sweep(m, h, nf, rng)
    if m.transport and m.hop:
        nf[:] = np.roll(nf, m.hop)


def run(m: Model, seed: int, out: str):
    scene = m.scene
    rng = np.random.default_rng(seed)
    h = scene.height.copy()
    nf = scene.flowing.copy()
    n = m.n
    site = np.arange(n, dtype=np.int64)
    row = "%d,%d,%d,%d\n" * n
    every = scene.profiles_every

    directory, base = os.path.split(os.path.abspath(out))
    tmp = os.path.join(directory, f".{base}.{os.getpid()}.partial")
    try:
        with open(tmp, "w", encoding="ascii", newline="") as f:

            def record(t):
                block = np.column_stack((np.full(n, t, np.int64), site, h, nf))
                f.write(row % tuple(block.ravel().tolist()))

            f.write("step,site,height,flowing\n")
            record(0)
            for t in range(1, scene.steps + 1):
                step(m, h, nf, rng)
                if t == scene.steps or (every is not None and t % every == 0):
                    record(t)
        os.replace(tmp, out)
    except OSError as e:
        _discard(tmp)
        raise BadInput(f"{out}: cannot write the profiles: {e.strerror}")
    except BaseException:
        _discard(tmp)
        raise


def _discard(path: str):
    try:
        os.unlink(path)
    except OSError:
        pass


def parse_args(argv):
    ap = argparse.ArgumentParser(
        description="Independent NumPy implementation of the BFS ripple model (conformance kit).",
        epilog="defects: " + "; ".join(f"{k}: {v}" for k, v in DEFECTS.items()),
    )
    ap.add_argument("case", help="folder holding scene.json and the initial profile")
    ap.add_argument("seed", nargs="?", help="one replica: the RNG seed (non-negative integer)")
    ap.add_argument("out", nargs="?", help="one replica: the CSV file to write")
    ap.add_argument("--seeds", help="a batch: comma-separated seeds")
    ap.add_argument("--out-dir", help="a batch: folder for <seed>.csv")
    ap.add_argument("--defect", choices=sorted(DEFECTS), help="plant a deliberate bug (see below)")
    args = ap.parse_args(argv)
    single = args.seed is not None or args.out is not None
    batch = args.seeds is not None or args.out_dir is not None
    if single == batch:
        ap.error("give either SEED OUT, or --seeds LIST --out-dir DIR")
    if single and (args.seed is None or args.out is None):
        ap.error("one replica needs both SEED and OUT")
    if batch and (args.seeds is None or args.out_dir is None):
        ap.error("a batch needs both --seeds and --out-dir")

    def seed_of(text):
        t = text.strip()
        if not (t.isascii() and t.isdigit()):
            ap.error(f"seed {text!r} is not a non-negative integer")
        return int(t)

    if single:
        jobs = [(seed_of(args.seed), args.out)]
    else:
        jobs = [(seed_of(s), None) for s in args.seeds.split(",")]
        jobs = [(s, os.path.join(args.out_dir, f"{s}.csv")) for s, _ in jobs]
    return args, jobs


def main(argv=None) -> int:
    args, jobs = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        scene = load_scene(args.case)
        model = Model(scene, args.defect)
        if args.out_dir is not None:
            try:
                os.makedirs(args.out_dir, exist_ok=True)
            except OSError as e:
                raise BadInput(f"{args.out_dir}: cannot create the output folder: {e.strerror}")
        for seed, out in jobs:
            run(model, seed, out)
    except Unsupported as e:
        print(f"bfs_numpy: not implemented: {e}", file=sys.stderr)
        return EXIT_UNSUPPORTED
    except BadInput as e:
        print(f"bfs_numpy: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return 0


if __name__ == "__main__":
    sys.exit(main())
