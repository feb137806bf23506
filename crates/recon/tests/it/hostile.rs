//! Hostile view-set files: deep nesting and floods must be syntax or field errors, never a crash.

use cellscan_recon::{Error, ViewSet};
use std::path::Path;

fn syntax(text: &str, toml: bool) -> String {
    let file = Path::new(if toml {
        "/x/views.toml"
    } else {
        "/x/views.json"
    });
    match ViewSet::parse(text, toml, file) {
        Err(Error::Syntax { file: f, message }) => {
            assert_eq!(f, file);
            message
        }
        Err(e) => panic!("expected a syntax error, got {e}"),
        Ok(_) => panic!("expected an error"),
    }
}

#[test]
fn deeply_nested_json_and_toml_are_syntax_errors() {
    let json = format!(
        r#"{{"unit": "mm", "world_from_base": {}"#,
        "[".repeat(100_000)
    );
    let m = syntax(&json, false);
    assert!(m.contains("recursion limit"), "{m}");
    // Nested views: a struct read from a list stops at its first field.
    let json = format!(r#"{{"unit": "mm", "views": {}"#, "[".repeat(100_000));
    let m = syntax(&json, false);
    assert!(m.contains("line 1 column 26"), "{m}");
    let pose = format!(
        r#"{{"unit": "mm", "views": [{{"cloud": "a.ply", "world_from_camera": {}}}]}}"#,
        "{\"a\":".repeat(100_000)
    );
    let m = syntax(&pose, false);
    assert!(m.contains("line 1 column"), "{m}");
    let toml = format!("unit = \"mm\"\nworld_from_base = {}\n", "[".repeat(100_000));
    let m = syntax(&toml, true);
    assert!(m.contains("line 2"), "{m}");
    let toml = format!(
        "unit = \"mm\"\nworld_from_base = {}\n",
        "{a = ".repeat(100_000)
    );
    let m = syntax(&toml, true);
    assert!(m.contains("line 2"), "{m}");
}

#[test]
fn a_flood_of_views_without_names_is_a_field_error() {
    let views = vec![r#"{"cloud": "/nonexistent/a.ply"}"#; 10_000].join(",");
    let json = format!(r#"{{"unit": "mm", "views": [{views}]}}"#);
    let err = ViewSet::parse(&json, false, Path::new("/x/v.json")).unwrap_err();
    assert!(matches!(err, Error::Field { .. }), "{err}");
}
