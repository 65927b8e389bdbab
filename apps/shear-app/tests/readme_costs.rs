//! The README's scene table is the recorded measurement (issue [polish] §4): its block between
//! the scene-costs markers is the one `benches/examples/scene_costs.rs` wrote to
//! `benches/SCENE-COSTS.md`, dated and with its machine, and every shipped scene has a row.

use std::path::PathBuf;

const BEGIN: &str = "<!-- scene-costs:begin -->";
const END: &str = "<!-- scene-costs:end -->";

fn block(text: &str, what: &str) -> String {
    let a = text.find(BEGIN).unwrap_or_else(|| panic!("{what}: no {BEGIN}"));
    let b = text.find(END).unwrap_or_else(|| panic!("{what}: no {END}"));
    assert!(a < b, "{what}: markers out of order");
    text[a..b + END.len()].to_string()
}

#[test]
fn readme_scene_costs_are_the_recorded_measurement() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let record = std::fs::read_to_string(root.join("benches/SCENE-COSTS.md")).unwrap();
    let (shown, measured) = (block(&readme, "README.md"), block(&record, "benches/SCENE-COSTS.md"));
    assert_eq!(
        shown, measured,
        "README's scene costs differ from benches/SCENE-COSTS.md: re-run scene_costs"
    );
    assert!(
        measured.contains("Measured 20") && measured.contains(" UTC on "),
        "no date and machine: {measured}"
    );
    for app in ["shear-app", "tube-app"] {
        let dir = format!("apps/{app}/scenes");
        for entry in std::fs::read_dir(root.join(&dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let name = format!("{app}: `{}`", path.file_name().unwrap().to_string_lossy());
                assert!(measured.contains(&name), "{name} ({dir}) has no measured row: re-run scene_costs");
            }
        }
    }
}
