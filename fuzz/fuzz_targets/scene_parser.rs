//! Fuzzes the scene parser: any bytes must give a scene or a named error, never a panic, an
//! abort or an unbounded allocation — through parsing, validation, placement and the effects
//! decision (everything a run does before its set-up).
//!
//! ```text
//! cd fuzz && cargo +nightly fuzz run scene_parser corpus/scene_parser seeds -- -max_total_time=60
//! ```
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(scene) = ifem_core::scene::Scene::from_toml(text) else { return };
    let _ = scene.validate();
    if let Ok(placements) = scene.placements() {
        let _ = ifem_core::effects::Effects::resolve(&scene, placements.len());
    }
    let _ = scene.morse();
    let _ = scene.material();
    let _ = scene.membrane();
});
