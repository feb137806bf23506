//! Hostile pose files: deep nesting, huge numbers of tokens, NaN and overflow, must be errors.

use cellscan_geom::{PoseError, parse_pose};

#[test]
fn deeply_nested_json_is_a_syntax_error() {
    for inner in ["[", "{\"a\":"] {
        let text = format!("{{\"matrix\": {}", inner.repeat(100_000));
        match parse_pose(&text) {
            Err(PoseError::Json { line, message, .. }) => {
                assert_eq!(line, 1);
                assert!(message.contains("recursion limit"), "{message}");
            }
            other => panic!("expected a JSON error, got {other:?}"),
        }
    }
}

#[test]
fn a_bracket_flood_or_a_million_numbers_is_a_count_error() {
    let text = "[".repeat(100_000);
    assert!(matches!(
        parse_pose(&text),
        Err(PoseError::TokenCount { found: 0 })
    ));
    let text = "1 ".repeat(1_000_000);
    assert!(matches!(
        parse_pose(&text),
        Err(PoseError::TokenCount { found: 1_000_000 })
    ));
}

#[test]
fn non_finite_and_overflowing_numbers_are_refused() {
    for t in ["1e999", "NaN", "inf"] {
        let text = format!("1 0 0 {t}\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
        assert!(parse_pose(&text).is_err(), "{t}");
    }
    let json = r#"{"translation": [1e999, 0, 0], "quaternion": [0, 0, 0, 1]}"#;
    assert!(parse_pose(json).is_err());
    let json = r#"{"xyzrpy": [0, 0, 0, 1e400, 0, 0], "convention": "kuka"}"#;
    assert!(parse_pose(json).is_err(), "an angle past f64");
}
