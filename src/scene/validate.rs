//! Cross-field checks and the conversion of a parsed scene to core types.

use super::schema::{self, Effect, InitialKind, QuantityName, Scene};
use super::{SceneError, Source, locate};
use crate::engine::OutputSpec;
use crate::engine::RunSpec;
use crate::init::{Bump, BumpShape, Profile};
use crate::model::bfs::{BfsParams, mass_excess};
use crate::model::{Avalanche, KernelSpec, ModelParams, NoParams};
use crate::observe::Quantity;
use crate::tracers::TracerSpec;
use crate::update::{Effects, Order, Sampler};

/// Errors located at a key path of the scene text.
struct Ctx<'a> {
    src: &'a Source,
    overridden: bool,
}

impl Ctx<'_> {
    fn err(&self, path: &str, msg: impl std::fmt::Display) -> SceneError {
        let mut at = locate::find(&self.src.text, path);
        // Fall back to the nearest enclosing key that is in the text.
        let mut p = path;
        while at.is_none() {
            match p.rfind('.') {
                Some(i) => {
                    p = &p[..i];
                    at = locate::find(&self.src.text, p);
                }
                None => break,
            }
        }
        let note = if self.overridden { " (after --set overrides)" } else { "" };
        SceneError::new(&self.src.origin, at, format!("{path}: {msg}{note}"))
    }
}

/// A scene in core form, with what the resolved scene records of it.
pub struct Converted {
    pub run: RunSpec,
    pub output: OutputSpec,
    pub on: On,
    /// The xxh3-64 (hex) of a `file` profile's bytes, as read.
    pub profile_xxh3: Option<String>,
}

pub fn convert(s: &Scene, src: &Source, overridden: bool) -> Result<Converted, SceneError> {
    let cx = Ctx { src, overridden };
    let sites = s.lattice.sites.0;
    let flowing_layer = s.model.kind.facts().flowing;
    for (set, path) in [(s.transport.is_some(), "transport"), (s.update.deposition.is_some(), "update.deposition")] {
        if set && !flowing_layer {
            return Err(cx.err(
                path,
                format!(
                    "is a BFS setting; model kind {} has no flowing grains to transport or deposit",
                    s.model.kind.name()
                ),
            ));
        }
    }
    let binomial_bfs = flowing_layer && s.update.deposition.unwrap_or_default() == schema::Sampler::Binomial;
    if !s.update.precision.is_exact() && !binomial_bfs {
        return Err(cx.err(
            "update.precision",
            "approximates the binomial deposition of BFS; allowed with model kind bfs and update.deposition \
             binomial only (or precision: exact)",
        ));
    }
    let hop = s.transport.unwrap_or_default().hop.0;
    let on = effects(&cx, s)?;
    let model = model(&cx, &s.model, &on)?;
    let effects = Effects {
        deposition: on.has(Effect::Deposition),
        erosion: on.has(Effect::Erosion),
        transport: on.has(Effect::Transport),
    };
    let with_tracers = on.has(Effect::Tracers);
    let avalanche = match (on.has(Effect::Avalanche), s.avalanche) {
        (true, Some(b)) => Some(Avalanche { slope: b.slope.0, lee_only: b.faces == schema::Faces::Lee }),
        (true, None) => {
            return Err(cx.err(
                "avalanche",
                "the avalanche effect needs its threshold: add `avalanche: { slope: N }` (grains per site, N ≥ 1)",
            ));
        }
        (false, Some(_)) => {
            return Err(cx.err("avalanche", "is set but `avalanche` is not in effects; add it or remove this block"));
        }
        (false, None) => None,
    };
    let tracers = match (with_tracers, s.tracers) {
        (false, Some(_)) => {
            return Err(cx.err("tracers", "is set but `tracers` is not in effects; add it or remove this block"));
        }
        (true, _) if !effects.transport => {
            return Err(cx.err("effects", "tracers move with the flowing grains: they need `transport` in effects"));
        }
        (true, _) if hop.is_multiple_of(sites) => {
            return Err(cx.err(
                "transport.hop",
                format!("{} is a multiple of lattice.sites = {sites}: tracers would never move; allowed with tracers: hop mod sites ≠ 0", hop),
            ));
        }
        (true, block) => {
            let b = block.unwrap_or_default();
            Some(TracerSpec { count: b.count.0 as usize, max_distance: b.max_distance.0 })
        }
        (false, None) => None,
    };
    let quantities = quantities(&cx, &s.observe.quantities)?;
    let (profile, profile_xxh3) = profile(&cx, &s.initial, sites)?;
    let flowing = s.initial.flowing;
    if flowing > 0 && !model.facts().flowing {
        return Err(cx.err(
            "initial.flowing",
            format!("{flowing}: model kind {} has no flowing grains; allowed: 0", s.model.kind.name()),
        ));
    }
    if let Profile::State { flowing: per_site, .. } = &profile {
        if flowing > 0 {
            return Err(cx.err(
                "initial.flowing",
                format!("{flowing}: the profile file sets the flowing layer (its `flowing` column); allowed: 0"),
            ));
        }
        if per_site.iter().any(|&f| f > 0) && !model.facts().flowing {
            return Err(cx.err(
                "initial.path",
                format!(
                    "the profile file has flowing grains, and model kind {} has none; allowed: a `flowing` column of 0",
                    s.model.kind.name()
                ),
            ));
        }
    }
    check_mass(&cx, sites, model.mass_window(), profile.max_height(), flowing.max(profile.max_flowing()))?;
    if s.output.spacetime_every.is_some() && !s.output.spacetime {
        return Err(
            cx.err("output.spacetime_every", "is set but output.spacetime is false; set spacetime: true or remove it")
        );
    }
    if let Some(every) = s.output.spacetime_every {
        let rows = (s.steps / every.0).saturating_add(2);
        if rows > crate::engine::MAX_SPACETIME_ROWS {
            return Err(cx.err(
                "output.spacetime_every",
                format!(
                    "{} gives {rows} space–time records over {} steps; allowed: at most {} (spacetime_every ≥ {})",
                    every.0,
                    s.steps,
                    crate::engine::MAX_SPACETIME_ROWS,
                    s.steps.div_ceil(crate::engine::MAX_SPACETIME_ROWS - 2)
                ),
            ));
        }
    }
    let kernel = KernelSpec {
        seed: s.seed,
        sites: sites as usize,
        model,
        order: match s.update.order {
            schema::Order::Synchronous => Order::Synchronous,
            schema::Order::Ascending => Order::Ascending,
            schema::Order::Descending => Order::Descending,
            schema::Order::Random => Order::Random,
        },
        sampler: match (s.update.deposition.unwrap_or_default(), s.update.precision) {
            (schema::Sampler::Binomial, schema::Precision::Exact) => Sampler::Binomial,
            (schema::Sampler::Binomial, schema::Precision::Grain16) => Sampler::Grain16,
            (schema::Sampler::PerGrain, _) => Sampler::PerGrain,
        },
        effects,
        hop,
        avalanche,
    };
    let output = OutputSpec {
        observe_every: s.observe.every.0,
        quantities,
        profiles_every: s.output.profiles_every.map(|e| e.0),
        spacetime_every: s
            .output
            .spacetime
            .then(|| s.output.spacetime_every.map_or(s.steps.div_ceil(500).max(1), |e| e.0)),
    };
    Ok(Converted { run: RunSpec { kernel, steps: s.steps, profile, flowing, tracers }, output, on, profile_xxh3 })
}

/// The effects that are on: the scene's list, or the model kind's default.
pub struct On(Vec<Effect>);

impl On {
    pub fn has(&self, e: Effect) -> bool {
        self.0.contains(&e)
    }

    pub fn list(&self) -> Vec<Effect> {
        self.0.clone()
    }
}

fn effects(cx: &Ctx, s: &Scene) -> Result<On, SceneError> {
    let kind = s.model.kind;
    let facts = kind.facts();
    let Some(list) = &s.effects else {
        return Ok(On(facts.default_effects.iter().map(|n| Effect::from_name(n).expect("a scene effect")).collect()));
    };
    let mut seen = Vec::new();
    for &x in list {
        if !facts.effects.contains(&x.name()) {
            return Err(cx.err(
                "effects",
                format!(
                    "{} is not an effect of model kind {}; allowed: {}",
                    x.name(),
                    kind.name(),
                    facts.effects.join(", ")
                ),
            ));
        }
        if seen.contains(&x) {
            return Err(cx.err("effects", format!("{} is listed twice; each effect may appear once", x.name())));
        }
        seen.push(x);
    }
    if let Some((_, why)) = facts.required_effects.iter().find(|(e, _)| !seen.iter().any(|x| x.name() == *e)) {
        return Err(cx.err("effects", *why));
    }
    Ok(On(seen))
}

/// The model's parameters: exactly the fields of its kind.
fn model(cx: &Ctx, m: &schema::Model, on: &On) -> Result<ModelParams, SceneError> {
    let fields = m.kind.fields();
    let present = m.present();
    for f in &present {
        if !fields.contains(f) {
            return Err(cx.err(
                &format!("model.{f}"),
                format!("is not a parameter of model kind {}; allowed: kind, {}", m.kind.name(), fields.join(", ")),
            ));
        }
    }
    for f in fields {
        if !present.contains(f) {
            return Err(
                cx.err("model", format!("missing `{f}`: model kind {} needs {}", m.kind.name(), fields.join(", ")))
            );
        }
    }
    let no = || NoParams {
        q: m.q.map_or(0.0, |v| v.0),
        l0: m.l0.map_or(0.0, |v| v.0),
        b: m.b.map_or(0.0, |v| v.0),
        d: m.d.map_or(0.0, |v| v.0),
        saltation: on.has(Effect::Saltation),
        creep: on.has(Effect::Creep),
    };
    Ok(match m.kind {
        schema::ModelKind::Bfs => ModelParams::Bfs(BfsParams {
            window: m.window.map_or(1, |v| v.0),
            shift: m.shift.unwrap_or(0),
            beta_erosion: m.beta_erosion.map_or(0.0, |v| v.0),
            beta_deposition: m.beta_deposition.map_or(0.0, |v| v.0),
            defect: Default::default(),
        }),
        schema::ModelKind::NishimoriOuchi => ModelParams::NishimoriOuchi(no()),
        schema::ModelKind::Sca => ModelParams::Sca(no()),
    })
}

fn quantities(cx: &Ctx, list: &[QuantityName]) -> Result<Vec<Quantity>, SceneError> {
    let mut out: Vec<Quantity> = Vec::new();
    for q in list {
        let q = match q {
            QuantityName::HMax => Quantity::HMax,
            QuantityName::Crest => Quantity::Crest,
            QuantityName::Trough => Quantity::Trough,
            QuantityName::Mean => Quantity::Mean,
            QuantityName::Roughness => Quantity::Roughness,
            QuantityName::Flowing => Quantity::Flowing,
            QuantityName::Mass => Quantity::Mass,
            QuantityName::Ripples => Quantity::Ripples,
            QuantityName::Wavelength => Quantity::Wavelength,
            QuantityName::WavelengthSpectral => Quantity::WavelengthSpectral,
            QuantityName::Sigma => Quantity::Sigma,
            QuantityName::SigmaMean => Quantity::SigmaMean,
            QuantityName::Repose => Quantity::Repose,
            QuantityName::RippleHeight => Quantity::RippleHeight,
        };
        if out.contains(&q) {
            return Err(
                cx.err("observe.quantities", format!("{} is listed twice; each quantity may appear once", q.name()))
            );
        }
        out.push(q);
    }
    Ok(out)
}

/// The profile, and the hash of its file for a `file` profile.
fn profile(cx: &Ctx, i: &schema::Initial, sites: u64) -> Result<(Profile, Option<String>), SceneError> {
    let (required, optional) = i.kind.fields();
    for f in i.present() {
        if !required.contains(&f) && !optional.contains(&f) {
            let allowed: Vec<&str> = required.iter().chain(optional).copied().chain(["flowing"]).collect();
            return Err(cx.err(
                &format!("initial.{f}"),
                format!("is not a field of kind {}; allowed: {}", i.kind.name(), allowed.join(", ")),
            ));
        }
    }
    for f in required {
        if !i.present().contains(f) {
            return Err(
                cx.err("initial", format!("missing `{f}`: kind {} needs {}", i.kind.name(), required.join(", ")))
            );
        }
    }
    let p = match i.kind {
        InitialKind::Flat => Profile::Flat { height: i.height.unwrap_or(0), noise: i.noise.unwrap_or(2) },
        InitialKind::Uniform => {
            let (lo, hi) = (i.lo.unwrap_or(0), i.hi.unwrap_or(0));
            if lo > hi {
                return Err(cx.err("initial.hi", format!("{hi} is below lo = {lo}; allowed: hi ≥ lo")));
            }
            Profile::Uniform { lo, hi }
        }
        InitialKind::Sine => {
            let (mean, amplitude) = (i.mean.unwrap_or(0), i.amplitude.unwrap_or(0));
            if amplitude > mean {
                return Err(cx.err(
                    "initial.amplitude",
                    format!(
                        "{amplitude} exceeds mean = {mean}; heights cannot go below bedrock; allowed: amplitude ≤ mean"
                    ),
                ));
            }
            let periods = i.periods.unwrap_or(0);
            // sin(2π·p·i/N) is 0 at every site i exactly when N divides 2p:
            // the amplitude would be silently ignored (a flat bed).
            if amplitude > 0 && (2 * periods as u128).is_multiple_of(sites as u128) {
                return Err(cx.err(
                    "initial.periods",
                    format!(
                        "{periods} gives a flat bed on {sites} sites (the sine is 0 at every site), so the amplitude \
                         {amplitude} would be ignored; allowed: periods ≥ 1 with 2·periods not a multiple of lattice.sites"
                    ),
                ));
            }
            Profile::Sine { mean, amplitude, periods }
        }
        InitialKind::Bumps => {
            let mut bumps = Vec::new();
            for (k, b) in i.bumps.as_deref().unwrap_or_default().iter().enumerate() {
                let at = format!("initial.bumps[{k}]");
                if !(b.position.is_finite() && b.position >= 0.0 && b.position < sites as f64) {
                    return Err(cx.err(
                        &at,
                        format!("position {} is not allowed; allowed: 0 ≤ position < sites = {sites}", b.position),
                    ));
                }
                if !(b.width.is_finite() && b.width > 0.0) {
                    return Err(cx.err(&at, format!("width {} is not allowed; allowed: finite numbers > 0", b.width)));
                }
                let shape = match b.shape {
                    schema::BumpShape::Triangle => BumpShape::Triangle,
                    schema::BumpShape::Gaussian => BumpShape::Gaussian,
                };
                bumps.push(Bump { shape, position: b.position, height: b.height, width: b.width });
            }
            Profile::Bumps { base: i.base.unwrap_or(0), bumps }
        }
        InitialKind::File => {
            let ((heights, flowing), hash) =
                read_profile(cx, i.path.as_deref().unwrap_or_default(), i.xxh3.as_deref(), sites)?;
            let p = match flowing {
                Some(flowing) => Profile::State { heights, flowing },
                None => Profile::Heights(heights),
            };
            return Ok((p, Some(hash)));
        }
    };
    Ok((p, None))
}

/// The hash a resolved scene records of a profile file: xxh3-64 of its
/// bytes, 16 lowercase hex digits.
pub fn file_hash(bytes: &[u8]) -> String {
    format!("{:016x}", xxhash_rust::xxh3::xxh3_64(bytes))
}

/// The `file` profile: a CSV with a `height` column (and optionally a
/// `flowing` one), or one bare column, and the hash of its bytes. With `recorded` (the hash in a resolved
/// scene), a file of other content is refused.
fn read_profile(
    cx: &Ctx,
    path: &str,
    recorded: Option<&str>,
    sites: u64,
) -> Result<(super::profile::Columns, String), SceneError> {
    let full = match &cx.src.dir {
        Some(d) => d.join(path),
        None => path.into(),
    };
    let shown = full.display().to_string();
    let cannot = |e: String| cx.err("initial.path", format!("cannot read {shown}: {e}"));
    if full.is_dir() {
        return Err(cx.err("initial.path", format!("{shown} is a folder, not a profile file")));
    }
    // 30 bytes a row is far more than a height needs.
    let bytes = super::read_at_most(&full, 30 * sites + 1024)
        .map_err(|e| cannot(e.to_string()))?
        .map_err(|n| cx.err("initial.path", format!("{shown} is {n} bytes or more, too large for {sites} sites")))?;
    let hash = file_hash(&bytes);
    if let Some(want) = recorded {
        if want.len() != 16 || !want.bytes().all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b)) {
            return Err(cx.err("initial.xxh3", format!("{want:?} is not a hash; allowed: 16 lowercase hex digits")));
        }
        if want != hash {
            return Err(cx.err(
                "initial.xxh3",
                format!(
                    "{shown}: its content differs from the one the scene was resolved with (xxh3 {want}, now \
                     {hash}); restore the file, or remove initial.xxh3 from the scene to use its new content"
                ),
            ));
        }
    }
    let text = super::without_bom(String::from_utf8(bytes).map_err(|e| {
        SceneError::new(&shown, Some(super::first_bad_byte(&e)), "the profile file is not valid UTF-8")
    })?);
    let (h, flowing) = super::profile::parse(&shown, &text)?;
    if h.len() as u64 != sites {
        return Err(cx.err("initial.path", format!("{shown} has {} heights but lattice.sites is {sites}", h.len())));
    }
    Ok(((h, flowing), hash))
}

fn check_mass(cx: &Ctx, sites: u64, window: u64, max_h: u64, flowing: u64) -> Result<(), SceneError> {
    mass_excess(sites, window, max_h, flowing).map_or(Ok(()), |m| Err(cx.err("initial", m)))
}
