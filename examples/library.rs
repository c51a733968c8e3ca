//! Using `ripples` as a library: load a bundled scene, override a value,
//! run it in memory and read observables. `cargo run --release --example library`

use ripples::observe::{Quantity, measure};

fn main() {
    let scene = ripples::bundled::find("ripple-evolution").expect("bundled");
    let loaded = ripples::scene::load(&scene.source(), &["steps=1000".to_string()]).expect("valid scene");
    let state = ripples::engine::run(&loaded.run, 2).expect("thread pool");
    let v = measure(&state, &[Quantity::HMax, Quantity::Roughness]);
    println!("after {} steps: h_max = {}, roughness = {}", state.step, v[0], v[1]);
    println!("digest: {}", ripples::lattice::digest_hex(state.digest()));
}
