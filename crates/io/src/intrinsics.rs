//! Pinhole camera intrinsics, from a RealSense-style JSON, an Open3D `PinholeCameraIntrinsic` JSON
//! or explicit `fx, fy, cx, cy`.
//!
//! Accepted JSON (the object itself, or its `"intrinsics"`, `"depth"` or `"depth_intrinsics"` member):
//! - RealSense: `fx, fy, ppx, ppy, width, height`, optional `depth_scale` (metres per unit, also read
//!   from the top level), optional `model` and `coeffs` (kept, not applied: depth streams are rectified);
//! - Open3D: `width, height, intrinsic_matrix` (9 numbers, column-major 3x3);
//! - plain: `fx, fy, cx, cy, width, height`.

use crate::{Error, Place};
use serde_json::{Map, Value};
use std::path::Path;

/// A pinhole camera: focal lengths and principal point in pixels, OpenCV axes (x right, y down, z forward).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeIntrinsics {
    /// Image width in pixels; 0 when not known (then not checked against the image).
    pub width: u32,
    /// Image height in pixels; 0 when not known.
    pub height: u32,
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels (pixel centres at integer coordinates).
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
}

impl PinholeIntrinsics {
    /// Intrinsics from explicit values, image size unknown (`width = height = 0`).
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64) -> Self {
        Self {
            width: 0,
            height: 0,
            fx,
            fy,
            cx,
            cy,
        }
    }

    /// What is wrong with the values, if anything (focal lengths must be finite and positive).
    pub fn problem(&self) -> Option<String> {
        let finite = [self.fx, self.fy, self.cx, self.cy]
            .iter()
            .all(|v| v.is_finite());
        (!finite || self.fx <= 0.0 || self.fy <= 0.0).then(|| {
            format!(
                "fx = {}, fy = {}, cx = {}, cy = {}: focal lengths must be positive and all finite",
                self.fx, self.fy, self.cx, self.cy
            )
        })
    }
}

/// Lens distortion as a RealSense JSON gives it (kept for the record; not applied).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Distortion {
    /// The model name, e.g. `Brown Conrady` or `Inverse Brown Conrady`.
    pub model: Option<String>,
    /// The coefficients, in the model's order.
    pub coeffs: Vec<f64>,
}

/// Everything a camera JSON file holds.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraFile {
    /// The pinhole model.
    pub intrinsics: PinholeIntrinsics,
    /// Metres per depth unit, when the file gives it (RealSense `depth_scale`).
    pub depth_scale: Option<f64>,
    /// Lens distortion, when the file gives it.
    pub distortion: Option<Distortion>,
}

/// Reads the intrinsics of a camera JSON file; see [`read_camera`].
///
/// # Errors
/// As [`read_camera`].
pub fn read_intrinsics(path: &Path) -> Result<PinholeIntrinsics, Error> {
    Ok(read_camera(path)?.intrinsics)
}

/// Reads a camera JSON file (RealSense, Open3D or plain; see the module doc).
///
/// # Errors
/// [`Error::Io`], and [`Error::Parse`] for bad JSON (its line) or a missing or bad field (its name).
pub fn read_camera(path: &Path) -> Result<CameraFile, Error> {
    let text = crate::read_text_file(path)?;
    parse_camera(&text).map_err(|(place, m)| Error::parse(path, place, m))
}

type Bad = (Place, String);

fn field<'a>(obj: &'a Map<String, Value>, name: &str) -> Option<&'a Value> {
    obj.get(name)
}

fn number(obj: &Map<String, Value>, name: &str) -> Result<Option<f64>, Bad> {
    match field(obj, name) {
        None | Some(Value::Null) => Ok(None),
        Some(v) => match v.as_f64() {
            Some(x) if x.is_finite() => Ok(Some(x)),
            _ => Err((
                Place::Section(name.into()),
                format!("`{v}` is not a finite number"),
            )),
        },
    }
}

fn size(obj: &Map<String, Value>, name: &str) -> Result<Option<u32>, Bad> {
    match field(obj, name) {
        None | Some(Value::Null) => Ok(None),
        Some(v) => match v.as_u64().and_then(|x| u32::try_from(x).ok()) {
            Some(x) => Ok(Some(x)),
            None => Err((
                Place::Section(name.into()),
                format!("`{v}` is not an image size"),
            )),
        },
    }
}

fn need(obj: &Map<String, Value>, name: &str) -> Result<f64, Bad> {
    number(obj, name)?.ok_or_else(|| (Place::Section(name.into()), "missing".into()))
}

/// Parses the text of a camera JSON file; errors carry the place (line or field name).
fn parse_camera(text: &str) -> Result<CameraFile, Bad> {
    let root: Value = serde_json::from_str(text)
        .map_err(|e| (Place::Line(e.line()), format!("not valid JSON: {e}")))?;
    let Value::Object(root) = root else {
        return Err((Place::Line(1), "expected a JSON object".into()));
    };
    let obj = ["intrinsics", "depth_intrinsics", "depth"]
        .iter()
        .find_map(|k| root.get(*k).and_then(Value::as_object))
        .unwrap_or(&root);
    let width = size(obj, "width")?.or(size(&root, "width")?).unwrap_or(0);
    let height = size(obj, "height")?.or(size(&root, "height")?).unwrap_or(0);
    let (fx, fy, cx, cy) = if let Some(m) = field(obj, "intrinsic_matrix") {
        let bad = || {
            let m = "expected 9 numbers (a column-major 3x3)".to_string();
            (Place::Section("intrinsic_matrix".into()), m)
        };
        let m: Vec<f64> = m
            .as_array()
            .ok_or_else(bad)?
            .iter()
            .filter_map(Value::as_f64)
            .collect();
        if m.len() != 9 {
            return Err(bad());
        }
        (m[0], m[4], m[6], m[7])
    } else if obj.contains_key("ppx") || obj.contains_key("ppy") {
        (
            need(obj, "fx")?,
            need(obj, "fy")?,
            need(obj, "ppx")?,
            need(obj, "ppy")?,
        )
    } else if obj.contains_key("fx") {
        (
            need(obj, "fx")?,
            need(obj, "fy")?,
            need(obj, "cx")?,
            need(obj, "cy")?,
        )
    } else {
        return Err((
            Place::Section("intrinsics".into()),
            "no camera found: expected `intrinsic_matrix` (Open3D), `fx fy ppx ppy` (RealSense) \
             or `fx fy cx cy`"
                .into(),
        ));
    };
    let intrinsics = PinholeIntrinsics {
        width,
        height,
        fx,
        fy,
        cx,
        cy,
    };
    if let Some(p) = intrinsics.problem() {
        return Err((Place::Section("intrinsics".into()), p));
    }
    let depth_scale = number(obj, "depth_scale")?.or(number(&root, "depth_scale")?);
    if let Some(s) = depth_scale.filter(|s| *s <= 0.0) {
        return Err((
            Place::Section("depth_scale".into()),
            format!("{s} is not positive"),
        ));
    }
    let coeffs = match field(obj, "coeffs") {
        None => None,
        Some(v) => Some(
            v.as_array()
                .and_then(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
                .ok_or_else(|| (Place::Section("coeffs".into()), "expected numbers".into()))?,
        ),
    };
    let model = field(obj, "model")
        .and_then(Value::as_str)
        .map(str::to_string);
    let distortion = (coeffs.is_some() || model.is_some()).then(|| Distortion {
        model,
        coeffs: coeffs.unwrap_or_default(),
    });
    Ok(CameraFile {
        intrinsics,
        depth_scale,
        distortion,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn realsense_open3d_and_plain() {
        let rs = r#"{"width": 848, "height": 480, "ppx": 421.5, "ppy": 240.25, "fx": 430.1,
            "fy": 430.2, "model": "Brown Conrady", "coeffs": [0, 0, 0, 0, 0], "depth_scale": 0.001}"#;
        let c = parse_camera(rs).unwrap();
        assert_eq!(
            c.intrinsics,
            PinholeIntrinsics {
                width: 848,
                height: 480,
                fx: 430.1,
                fy: 430.2,
                cx: 421.5,
                cy: 240.25
            }
        );
        assert_eq!(c.depth_scale, Some(0.001));
        assert_eq!(c.distortion.unwrap().coeffs.len(), 5);
        let o3d = r#"{"width": 640, "height": 480, "intrinsic_matrix": [525, 0, 0, 0, 526, 0, 319.5, 239.5, 1]}"#;
        let c = parse_camera(o3d).unwrap();
        assert_eq!(
            (
                c.intrinsics.fx,
                c.intrinsics.fy,
                c.intrinsics.cx,
                c.intrinsics.cy
            ),
            (525.0, 526.0, 319.5, 239.5)
        );
        let nested =
            r#"{"depth_scale": 0.00025, "intrinsics": {"fx": 1, "fy": 2, "cx": 3, "cy": 4}}"#;
        let c = parse_camera(nested).unwrap();
        assert_eq!(c.depth_scale, Some(0.00025));
        assert_eq!(c.intrinsics.width, 0);
    }

    #[test]
    fn errors_name_the_place() {
        let cases = [
            ("{\"fx\": 1,\n \"fy\": }", "line 2"),
            (r#"{"fx": 1, "fy": 1, "cx": 1}"#, "cy: missing"),
            (r#"{"fx": -1, "fy": 1, "cx": 1, "cy": 1}"#, "positive"),
            (
                r#"{"width": 640, "intrinsic_matrix": [1, 2]}"#,
                "intrinsic_matrix: expected 9",
            ),
            (r#"{"width": -3, "fx": 1}"#, "width"),
            (r#"{"name": "camera"}"#, "no camera found"),
        ];
        for (text, what) in cases {
            let (place, m) = parse_camera(text).unwrap_err();
            let e = format!("{place}: {m}");
            assert!(e.contains(what), "{text}: {e}");
        }
    }
}
