//! Every shipped example and built-in is plausible: no unit-slip warning.

use std::path::PathBuf;

use vscpid_sim::scenario::plausibility_warnings;
use vscpid_sim::{builtin, builtin_names, Scenario};

#[test]
fn examples_and_builtins_give_no_plausibility_warning() {
    for name in builtin_names() {
        let s = builtin(name).unwrap();
        assert_eq!(plausibility_warnings(&s), Vec::<String>::new(), "{name}");
    }
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut count = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        if text
            .lines()
            .any(|l| l.trim_start().starts_with("[montecarlo"))
        {
            continue;
        }
        let s = Scenario::from_toml_file(&path).unwrap();
        assert_eq!(
            plausibility_warnings(&s),
            Vec::<String>::new(),
            "{}",
            path.display()
        );
        count += 1;
    }
    assert!(count >= 5, "only {count} examples");
}
