//! Hostile station and OpenCV YAML files: deep nesting and floods are errors naming the file.

use cellscan_calib::{CalibError, parse_camodocal_stations, parse_opencv_yaml, parse_stations};
use cellscan_geom::LengthUnit;

fn syntax(text: &str) -> (usize, String) {
    match parse_stations(text, "st.json", LengthUnit::Metre) {
        Err(CalibError::Syntax {
            file,
            line,
            message,
        }) => {
            assert_eq!(file, "st.json");
            (line, message)
        }
        Err(e) => panic!("expected a syntax error, got {e}"),
        Ok(_) => panic!("expected an error"),
    }
}

#[test]
fn deeply_nested_station_files_are_syntax_errors() {
    let (line, m) = syntax(&format!(r#"{{"stations": {}"#, "[".repeat(100_000)));
    assert_eq!(line, 1);
    assert!(m.contains("recursion limit"), "{m}");
    let (_, m) = syntax(&format!(
        r#"{{"stations": [{{"base_from_flange": {}"#,
        "{\"a\":".repeat(100_000)
    ));
    assert!(m.contains("recursion limit"), "{m}");
    let (line, _) = syntax(&format!(
        "unit = \"mm\"\nstations = {}\n",
        "[".repeat(100_000)
    ));
    assert_eq!(line, 2);
    let (line, _) = syntax(&format!(
        "unit = \"mm\"\n\n[[stations]]\nbase_from_flange = {}\n",
        "{a = ".repeat(100_000)
    ));
    assert_eq!(line, 4);
}

#[test]
fn opencv_yaml_floods_are_errors_naming_the_line() {
    // A matrix whose data list is far longer than rows x cols, and one that never closes.
    let data = vec!["1."; 100_000].join(", ");
    let text = format!(
        "%YAML:1.0\nT1_0: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n   data: [ {data} ]\n"
    );
    let err = parse_opencv_yaml(&text, "p.yml").unwrap_err().to_string();
    assert!(err.contains("p.yml"), "{err}");
    let text = format!(
        "%YAML:1.0\nT1_0: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n   data: {}\n",
        "[".repeat(100_000)
    );
    let err = parse_opencv_yaml(&text, "p.yml").unwrap_err().to_string();
    assert!(err.contains("p.yml"), "{err}");
    // A frame count of 2^40 with no frames: nothing is sized by it (no pairs, at once).
    let text = "%YAML:1.0\nframe_count: 1099511627776\n";
    if let Ok(pairs) = parse_camodocal_stations(text, "p.yml") {
        assert!(pairs.is_empty(), "{pairs:?}");
    }
}
