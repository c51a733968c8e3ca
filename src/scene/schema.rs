//! The scene file format: serde types that exist only at the boundary.
//! Field-local ranges are checked while parsing (so errors carry the line
//! and column of the offending value); cross-field checks are in `validate`.

use serde::{Deserialize, Serialize};

/// A u64 newtype whose range is checked inside the deserializer's visitor,
/// so a violation is reported at the value's own line and column.
macro_rules! bounded {
    ($(#[$m:meta])* $name:ident, $min:expr, $max:expr) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
        #[serde(into = "u64")]
        pub struct $name(pub u64);

        impl $name {
            pub const MIN: u64 = $min;
            pub const MAX: u64 = $max;
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                d.deserialize_u64($crate::scene::schema::RangeVisitor { min: Self::MIN, max: Self::MAX }).map($name)
            }
        }

        impl From<$name> for u64 {
            fn from(v: $name) -> u64 {
                v.0
            }
        }
    };
}

pub(crate) use bounded as bounded_u64;

pub(crate) struct RangeVisitor {
    pub(crate) min: u64,
    pub(crate) max: u64,
}

impl RangeVisitor {
    fn out_of_range<E: serde::de::Error>(&self, v: impl std::fmt::Display) -> E {
        E::custom(format_args!("{v} is out of range; allowed: integers {}..={}", self.min, self.max))
    }
}

impl serde::de::Visitor<'_> for RangeVisitor {
    type Value = u64;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "an integer in {}..={}", self.min, self.max)
    }
    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<u64, E> {
        if (self.min..=self.max).contains(&v) { Ok(v) } else { Err(self.out_of_range(v)) }
    }
    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<u64, E> {
        match u64::try_from(v) {
            Ok(u) => self.visit_u64(u),
            Err(_) => Err(self.out_of_range(v)),
        }
    }
}

bounded!(
    /// `N`: at most 2^31 sites (the `random` order indexes sites with u32).
    Sites, 1, 1 << 31
);
bounded!(
    /// `R`: at most 2^24 (window sums stay far from overflow).
    Window, 1, 1 << 24
);
bounded!(
    /// Any positive interval in steps.
    Every, 1, u64::MAX
);
bounded!(
    /// Transport distance; taken modulo `N`.
    Hop, 1, u64::MAX
);

/// An inverse temperature: finite and `≥ 0`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(into = "f64")]
pub struct Beta(pub f64);

struct BetaVisitor;

impl serde::de::Visitor<'_> for BetaVisitor {
    type Value = f64;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a finite number ≥ 0")
    }
    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<f64, E> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(E::custom(format_args!("{v} is not allowed; allowed: finite numbers ≥ 0 (0 makes every move certain)")))
        }
    }
    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<f64, E> {
        self.visit_f64(v as f64)
    }
    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<f64, E> {
        self.visit_f64(v as f64)
    }
}

impl<'de> Deserialize<'de> for Beta {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_f64(BetaVisitor).map(Beta)
    }
}

impl From<Beta> for f64 {
    fn from(b: Beta) -> f64 {
        b.0
    }
}

/// A scene name: also the default output folder, so a plain file name.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(into = "String")]
pub struct Name(pub String);

struct NameVisitor;

impl serde::de::Visitor<'_> for NameVisitor {
    type Value = String;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a name of 1-100 characters A-Z a-z 0-9 - _ . not starting with '.' nor ending in '.partial'")
    }
    fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<String, E> {
        let ok = !v.is_empty()
            && v.len() <= 100
            && !v.starts_with('.')
            && v.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
        if !ok {
            return Err(E::custom(format_args!(
                "{v:?} is not allowed; allowed: 1-100 characters of A-Z a-z 0-9 - _ . not starting with '.'"
            )));
        }
        // The name is the default run folder (`out/<name>`), and `X.partial`
        // is where the run of `X` works until it finishes: a run of scene
        // `x` would take a finished run of scene `x.partial` for its own.
        if v.ends_with(".partial") {
            return Err(E::custom(format_args!(
                "{v:?} is not allowed: names ending in '.partial' are reserved for interrupted runs' folders"
            )));
        }
        Ok(v.to_owned())
    }
}

impl<'de> Deserialize<'de> for Name {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_str(NameVisitor).map(Name)
    }
}

impl From<Name> for String {
    fn from(n: Name) -> String {
        n.0
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub name: Name,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Written into resolved scenes; informational when read back.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ripples_version: Option<String>,
    pub seed: u64,
    pub steps: u64,
    pub lattice: Lattice,
    pub model: Model,
    #[serde(default, deserialize_with = "null_is_default")]
    pub update: Update,
    /// The processes that run; default: the model kind's own
    /// ([`crate::model::Facts::default_effects`]). Resolved scenes list them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effects: Option<Vec<Effect>>,
    /// BFS only; resolved BFS scenes always list it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transport: Option<Transport>,
    /// Settings of the `tracers` effect.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracers: Option<TracersBlock>,
    /// Settings of the `avalanche` effect (required with it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub avalanche: Option<AvalancheBlock>,
    pub initial: Initial,
    #[serde(default, deserialize_with = "null_is_default")]
    pub observe: Observe,
    #[serde(default, deserialize_with = "null_is_default")]
    pub output: Output,
}

/// A section given as `~` (or `null`) is the section left out, as a blank
/// one (`update:`) already is: in YAML the two are the same value, so they
/// must not be told apart (`~` used to be refused as "unit value").
fn null_is_default<'de, D, T>(d: D) -> Result<T, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de> + Default,
{
    Ok(Option::<T>::deserialize(d)?.unwrap_or_default())
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lattice {
    pub sites: Sites,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    #[default]
    Bfs,
    NishimoriOuchi,
    Sca,
}

impl ModelKind {
    /// The kind in core form; its facts (parameters, effects) are stated by
    /// its module in the model layer.
    pub fn core(self) -> crate::model::Kind {
        use crate::model::Kind;
        match self {
            ModelKind::Bfs => Kind::Bfs,
            ModelKind::NishimoriOuchi => Kind::NishimoriOuchi,
            ModelKind::Sca => Kind::Sca,
        }
    }

    pub fn facts(self) -> &'static crate::model::Facts {
        self.core().facts()
    }

    pub fn name(self) -> &'static str {
        self.facts().name
    }

    /// The parameter fields of each kind (all required).
    pub fn fields(self) -> &'static [&'static str] {
        self.facts().params
    }
}

/// The model: its kind and that kind's parameters, in one flat mapping (so
/// every value is parsed in place with its own line and column); which
/// fields a kind takes is checked in `validate`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    #[serde(default)]
    pub kind: ModelKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<Window>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shift: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta_erosion: Option<Beta>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta_deposition: Option<Beta>,
    /// Nishimori–Ouchi and SCA: grains sent per site per step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q: Option<Positive>,
    /// Jump length on bedrock (sites).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l0: Option<NonNegative>,
    /// Jump length per grain of height (sites per grain).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<NonNegative>,
    /// Creep coefficient.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d: Option<UnitInterval>,
}

impl Model {
    /// The names of the parameter fields that are present.
    pub fn present(&self) -> Vec<&'static str> {
        let all = [
            ("window", self.window.is_some()),
            ("shift", self.shift.is_some()),
            ("beta_erosion", self.beta_erosion.is_some()),
            ("beta_deposition", self.beta_deposition.is_some()),
            ("q", self.q.is_some()),
            ("l0", self.l0.is_some()),
            ("b", self.b.is_some()),
            ("d", self.d.is_some()),
        ];
        all.into_iter().filter(|f| f.1).map(|f| f.0).collect()
    }
}

/// A float newtype whose range is checked inside the deserializer, so a
/// violation is reported at the value's own line and column.
macro_rules! real {
    ($(#[$m:meta])* $name:ident, $ok:expr, $allowed:expr) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Serialize)]
        #[serde(into = "f64")]
        pub struct $name(pub f64);

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                d.deserialize_f64(RealVisitor { ok: $ok, allowed: $allowed }).map($name)
            }
        }

        impl From<$name> for f64 {
            fn from(v: $name) -> f64 {
                v.0
            }
        }
    };
}

struct RealVisitor {
    ok: fn(f64) -> bool,
    allowed: &'static str,
}

impl serde::de::Visitor<'_> for RealVisitor {
    type Value = f64;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(self.allowed)
    }
    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<f64, E> {
        if (self.ok)(v) { Ok(v) } else { Err(E::custom(format_args!("{v} is not allowed; allowed: {}", self.allowed))) }
    }
    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<f64, E> {
        self.visit_f64(v as f64)
    }
    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<f64, E> {
        self.visit_f64(v as f64)
    }
}

real!(
    /// Finite and `> 0`, at most 2^40 (grains per site per step).
    Positive, |v| v.is_finite() && v > 0.0 && v <= (1u64 << 40) as f64, "finite numbers > 0 and ≤ 2^40"
);
real!(
    /// Finite and `≥ 0`, at most 2^40.
    NonNegative, |v| v.is_finite() && (0.0..=(1u64 << 40) as f64).contains(&v), "finite numbers ≥ 0 and ≤ 2^40"
);
real!(
    /// In `[0, 1]`.
    UnitInterval, |v| (0.0..=1.0).contains(&v), "numbers in [0, 1]"
);

bounded!(
    /// The avalanche threshold `tan θ_r` in grains per site: at least 1 (at
    /// 0 a grain could hop back and forth forever).
    Slope, 1, 1 << 40
);

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AvalancheBlock {
    pub slope: Slope,
    /// Which faces topple: `both` (default) or `lee` (faces descending
    /// downwind only).
    #[serde(default)]
    pub faces: Faces,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Faces {
    #[default]
    Both,
    Lee,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Order {
    #[default]
    Synchronous,
    Ascending,
    Descending,
    Random,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampler {
    #[default]
    Binomial,
    PerGrain,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Update {
    #[serde(default)]
    pub order: Order,
    /// BFS only; resolved BFS scenes always list it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deposition: Option<Sampler>,
    /// BFS with the binomial sampler only. The exact kernel is the default
    /// and is not written into resolved scenes (so they stay as they were);
    /// an approximation always is.
    #[serde(default, skip_serializing_if = "Precision::is_exact")]
    pub precision: Precision,
}

/// Opt-in approximations of the kernel (`ripples cost` measures each one's
/// speed-up and bias against the exact kernel).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// The exact kernel.
    #[default]
    Exact,
    /// Sites with at most 4 flowing grains deposit grain by grain against
    /// 16-bit uniforms (`P_dep` rounded up to a multiple of 2^-16).
    Grain16,
}

impl Precision {
    pub fn is_exact(&self) -> bool {
        *self == Precision::Exact
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Effect {
    Deposition,
    Erosion,
    Transport,
    /// Passive tracers measuring deposition distances (see `tracers`).
    Tracers,
    /// Nishimori–Ouchi and SCA: jumps of `q` grains over `l0 + b·h` sites.
    Saltation,
    /// Nishimori–Ouchi and SCA: surface diffusion with coefficient `d`.
    Creep,
    /// Toppling wherever a slope exceeds `avalanche.slope` (any model).
    Avalanche,
}

impl Effect {
    pub const ALL: [Effect; 7] = [
        Effect::Deposition,
        Effect::Erosion,
        Effect::Transport,
        Effect::Tracers,
        Effect::Saltation,
        Effect::Creep,
        Effect::Avalanche,
    ];

    pub fn from_name(name: &str) -> Option<Effect> {
        Effect::ALL.into_iter().find(|e| e.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            Effect::Deposition => "deposition",
            Effect::Erosion => "erosion",
            Effect::Transport => "transport",
            Effect::Tracers => "tracers",
            Effect::Saltation => "saltation",
            Effect::Creep => "creep",
            Effect::Avalanche => "avalanche",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Transport {
    #[serde(default = "one_hop")]
    pub hop: Hop,
}

fn one_hop() -> Hop {
    Hop(1)
}

impl Default for Transport {
    fn default() -> Self {
        Transport { hop: one_hop() }
    }
}

bounded!(
    /// Tracer count: at most 2^24.
    TracerCount, 1, 1 << 24
);
bounded!(
    /// Histogram length of tracer distances: at most 2^24 bins.
    MaxDistance, 1, 1 << 24
);

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TracersBlock {
    #[serde(default = "thousand")]
    pub count: TracerCount,
    #[serde(default = "ten_thousand")]
    pub max_distance: MaxDistance,
}

fn thousand() -> TracerCount {
    TracerCount(1000)
}

fn ten_thousand() -> MaxDistance {
    MaxDistance(10_000)
}

impl Default for TracersBlock {
    fn default() -> Self {
        TracersBlock { count: thousand(), max_distance: ten_thousand() }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BumpShape {
    Triangle,
    Gaussian,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bump {
    #[serde(default = "triangle")]
    pub shape: BumpShape,
    pub position: f64,
    pub height: u64,
    pub width: f64,
}

fn triangle() -> BumpShape {
    BumpShape::Triangle
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialKind {
    Flat,
    Uniform,
    Sine,
    Bumps,
    File,
}

impl InitialKind {
    /// The fields each kind takes besides `kind` and `flowing`, required
    /// unless they have a default (listed in `optional`).
    pub fn fields(self) -> (&'static [&'static str], &'static [&'static str]) {
        match self {
            InitialKind::Flat => (&["height"], &["noise"]),
            InitialKind::Uniform => (&["lo", "hi"], &[]),
            InitialKind::Sine => (&["mean", "amplitude", "periods"], &[]),
            InitialKind::Bumps => (&["bumps"], &["base"]),
            InitialKind::File => (&["path"], &["xxh3"]),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            InitialKind::Flat => "flat",
            InitialKind::Uniform => "uniform",
            InitialKind::Sine => "sine",
            InitialKind::Bumps => "bumps",
            InitialKind::File => "file",
        }
    }
}

/// The initial profile. One flat mapping for every kind (so that each value
/// is parsed in place, with its own line and column); which fields a kind
/// takes is checked in `validate`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    pub kind: InitialKind,
    /// Flowing grains on every site at step 0.
    #[serde(default)]
    pub flowing: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lo: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hi: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periods: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bumps: Option<Vec<Bump>>,
    /// CSV with a `height` column (or one bare column), one row per site;
    /// relative to the scene file's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<String>,
    /// The xxh3-64 of the `file` profile's bytes (16 hex digits), written
    /// into resolved scenes; a scene that carries it refuses a file whose
    /// content has changed since.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub xxh3: Option<String>,
}

impl Initial {
    /// The names of the optional fields that are present.
    pub fn present(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        let mut add = |name, set: bool| {
            if set {
                v.push(name)
            }
        };
        add("height", self.height.is_some());
        add("noise", self.noise.is_some());
        add("lo", self.lo.is_some());
        add("hi", self.hi.is_some());
        add("mean", self.mean.is_some());
        add("amplitude", self.amplitude.is_some());
        add("periods", self.periods.is_some());
        add("base", self.base.is_some());
        add("bumps", self.bumps.is_some());
        add("path", self.path.is_some());
        add("xxh3", self.xxh3.is_some());
        v
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QuantityName {
    HMax,
    Crest,
    Trough,
    Mean,
    Roughness,
    Flowing,
    Mass,
    Ripples,
    Wavelength,
    WavelengthSpectral,
    Sigma,
    SigmaMean,
    Repose,
    RippleHeight,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Observe {
    #[serde(default = "hundred")]
    pub every: Every,
    #[serde(default = "default_quantities")]
    pub quantities: Vec<QuantityName>,
}

fn hundred() -> Every {
    Every(100)
}

fn default_quantities() -> Vec<QuantityName> {
    vec![QuantityName::HMax, QuantityName::Roughness, QuantityName::Flowing]
}

impl Default for Observe {
    fn default() -> Self {
        Observe { every: hundred(), quantities: default_quantities() }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Write `profiles.csv` with a snapshot every this many steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profiles_every: Option<Every>,
    /// Write `spacetime.png`.
    #[serde(default)]
    pub spacetime: bool,
    /// Steps between the space–time image's records; default: about 500
    /// records over the run (more than 1024 are binned into 1024 pixel rows).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacetime_every: Option<Every>,
}

#[cfg(test)]
mod tests {
    use super::ModelKind;
    use crate::model::Kind;

    /// A scene's `model.kind` is read by serde from the variant names; the
    /// model layer names kinds in `Facts::name`. They must be one name.
    #[test]
    fn every_model_kind_parses_from_its_core_name_and_back() {
        for kind in Kind::ALL {
            let parsed: ModelKind = serde_yaml::from_str(kind.name()).expect("a model kind");
            assert_eq!(parsed.core(), kind);
            assert_eq!(serde_yaml::to_string(&parsed).unwrap().trim(), kind.name());
        }
    }
}
