//! The committed key reference is the one the config types generate: changing a key, a
//! default, a limit or a doc comment without regenerating the page fails here (and so in CI).

use std::path::Path;

#[test]
fn committed_key_reference_matches_the_config_types() {
    let page = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/reference/scenario-keys.md");
    let committed = std::fs::read_to_string(&page).unwrap_or_default();
    let generated = fireswarm_experiment::keys::reference_markdown().unwrap();
    if committed != generated {
        let line = committed
            .lines()
            .zip(generated.lines())
            .position(|(a, b)| a != b)
            .map_or_else(|| "its length".to_string(), |i| format!("line {}", i + 1));
        panic!(
            "{} differs from what the config types generate (first at {line}); regenerate it with \
             `cargo run --release -- keys --out docs/reference/scenario-keys.md`",
            page.display()
        );
    }
}
