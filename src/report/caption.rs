//! The parameter line every figure carries under its title: which scene,
//! which lattice and model parameters, which update order and seed, and —
//! for figures of ensembles or sweeps — how many replicas and which
//! parameter takes which values. One function formats it for every figure
//! (`spacetime.png`, `ripples reproduce`, `ripples compare --models`), so
//! the figures name their parameters the same way.
//!
//! The line is a function of the resolved scene only (no times, thread
//! counts or paths), so a figure stays a deterministic function of its
//! scene. Items are joined by [`SEP`]; a figure too narrow for the line
//! wraps it at those separators.

use crate::model::KernelSpec;

/// Between the items of a parameter line (the place to wrap it).
pub const SEP: &str = " · ";

/// What a figure varies across its curves: shown as the set of values in
/// place of that parameter's single value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Varied<'a> {
    Nothing,
    /// BFS `S` (the curves of figs. 8 and 10).
    Shift(&'a [i64]),
    /// BFS `β_d` (fig. 9).
    BetaDeposition(&'a [f64]),
    /// Model kinds (the model comparison): the models' own parameters are
    /// not one set, so they go into the legend ([`model_items`]).
    Models(&'a [&'a str]),
    /// Update orders (the order comparison over time): they replace the
    /// line's one order.
    Orders(&'a [&'a str]),
}

/// What a figure shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params<'a> {
    /// The scene's name.
    pub scene: &'a str,
    pub kernel: &'a KernelSpec,
    /// Replicas of an ensemble figure.
    pub replicas: Option<usize>,
    pub varied: Varied<'a>,
}

impl<'a> Params<'a> {
    /// One run of `kernel` (no replicas, nothing varied).
    pub fn run(scene: &'a str, kernel: &'a KernelSpec) -> Self {
        Params { scene, kernel, replicas: None, varied: Varied::Nothing }
    }
}

fn set<T: std::fmt::Display>(name: &str, values: &[T]) -> String {
    let v: Vec<String> = values.iter().map(ToString::to_string).collect();
    format!("{name} ∈ {{{}}}", v.join(", "))
}

/// The model's key parameters, as items, as its module describes them
/// ([`crate::model::describe`]); `varied` replaces the varied parameter's
/// value by its set.
pub fn model_items(kernel: &KernelSpec, varied: Varied) -> Vec<String> {
    let d = crate::model::describe(kernel);
    let mut out: Vec<String> = d
        .params
        .iter()
        .map(|(symbol, value)| match (varied, *symbol) {
            (Varied::Shift(s), "S") => set("S", s),
            (Varied::BetaDeposition(b), "β_d") => set("β_d", b),
            _ => format!("{symbol} = {value}"),
        })
        .collect();
    out.extend(d.notes);
    out
}

/// The parameter line: scene name, `N`, the model kind unless it is BFS,
/// the model's key parameters (or, for a model comparison, the models
/// compared), update order, seed, then the replicas of an ensemble.
pub fn param_line(p: &Params) -> String {
    let k = p.kernel;
    let mut items = vec![p.scene.to_string(), format!("N = {}", k.sites)];
    match p.varied {
        Varied::Models(kinds) => items.push(format!("models {}", kinds.join(", "))),
        v => {
            if k.model.kind() != "bfs" {
                items.push(format!("model {}", k.model.kind()));
            }
            items.extend(model_items(k, v));
        }
    }
    match p.varied {
        Varied::Orders(orders) => items.push(format!("orders {}", orders.join(", "))),
        _ => items.push(format!("order {}", k.order.name())),
    }
    items.push(format!("seed {}", k.seed));
    match p.replicas {
        Some(1) => items.push("1 replica".into()),
        Some(r) => items.push(format!("{r} replicas")),
        None => {}
    }
    items.join(SEP)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene;

    fn kernel(name: &str, sets: &[&str]) -> KernelSpec {
        let b = crate::bundled::find(name).unwrap();
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        scene::load(&b.source(), &sets).unwrap().run.kernel
    }

    #[test]
    fn caption_bfs_line_names_every_parameter() {
        let k = kernel("ripple-evolution", &[]);
        assert_eq!(
            param_line(&Params::run("ripple-evolution", &k)),
            "ripple-evolution · N = 1024 · R = 32 · S = 8 · β_e = 1 · β_d = 1 · order synchronous · seed 42"
        );
        let k = kernel("ripple-evolution", &["model.beta_deposition=0.25", "update.order=random", "seed=7"]);
        let line = param_line(&Params { replicas: Some(8), ..Params::run("x", &k) });
        assert_eq!(line, "x · N = 1024 · R = 32 · S = 8 · β_e = 1 · β_d = 0.25 · order random · seed 7 · 8 replicas");
    }

    #[test]
    fn caption_bfs_line_shows_what_is_off_or_approximate() {
        let k = kernel("ripple-evolution", &["effects=[deposition, erosion]", "update.precision=grain16"]);
        let line = param_line(&Params::run("e", &k));
        assert!(line.ends_with("β_d = 1 · no transport · precision grain16 · order synchronous · seed 42"), "{line}");
        let k = kernel("bfs-avalanche", &[]);
        let line = param_line(&Params::run("bfs-avalanche", &k));
        assert_eq!(
            line,
            "bfs-avalanche · N = 2048 · R = 32 · S = 8 · β_e = 1 · β_d = 1 · avalanche slope 2 · order synchronous · \
             seed 23"
        );
    }

    #[test]
    fn caption_nishimori_ouchi_and_sca_lines_use_their_own_parameters() {
        let k = kernel("nishimori-ouchi", &[]);
        assert_eq!(
            param_line(&Params::run("nishimori-ouchi", &k)),
            "nishimori-ouchi · N = 1024 · model nishimori_ouchi · q = 1 · l₀ = 20 · b = 1 · D = 0.1 · order synchronous · \
             seed 21"
        );
        let k = kernel("sca", &[]);
        let line = param_line(&Params::run("sca", &k));
        assert_eq!(
            line,
            "sca · N = 1024 · model sca · q = 1 · l₀ = 20 · b = 1 · D = 0.1 · avalanche slope 3 · order synchronous · seed 22"
        );
        assert!(!line.contains("β") && !line.contains("R ="), "{line}");
    }

    #[test]
    fn caption_swept_parameters_show_their_values() {
        let k = kernel("sigma-evolution", &[]);
        let line =
            param_line(&Params { replicas: Some(4), varied: Varied::Shift(&[2, 4, 8, 16]), ..Params::run("s", &k) });
        assert!(line.contains(" · S ∈ {2, 4, 8, 16} · "), "{line}");
        assert!(line.ends_with(" · 4 replicas"), "{line}");
        let line = param_line(&Params { varied: Varied::BetaDeposition(&[0.1, 1.0, 3.0]), ..Params::run("d", &k) });
        assert!(line.contains(" · β_d ∈ {0.1, 1, 3} · "), "{line}");
        let k = kernel("nishimori-ouchi", &[]);
        let line = param_line(&Params {
            replicas: Some(1),
            varied: Varied::Models(&["bfs", "nishimori_ouchi", "sca"]),
            ..Params::run("nishimori-ouchi", &k)
        });
        assert_eq!(
            line,
            "nishimori-ouchi · N = 1024 · models bfs, nishimori_ouchi, sca · order synchronous · seed 21 · 1 replica"
        );
    }
}
