//! The steps of `cellscan filter`, parsed in the order they are given on the command line.

use crate::exit::BadInput;
use anyhow::Result;
use cellscan_geom::parse_length;

/// A neighbourhood as the steps write it: `20` (k nearest), `r5mm` (radius), `r5mm,30` (hybrid).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Neighbors {
    /// k nearest.
    Knn(usize),
    /// Within a radius (metres).
    Radius(f64),
    /// At most `max` within a radius.
    Hybrid(f64, usize),
}

/// One step of the pipeline.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// Axis-aligned crop.
    CropBox([f64; 6]),
    /// Crop by range from the sensor.
    CropRange(f64, f64),
    /// RANSAC plane removal.
    RemovePlane(f64),
    /// Keep the largest cluster.
    LargestCluster(f64),
    /// Voxel-average downsampling (size, Open3D anchoring).
    Voxel(f64, bool),
    /// Every k-th point.
    Uniform(usize),
    /// Random fraction with a seed.
    Random(f64, u64),
    /// Mean filter (neighbourhood, along the normal only).
    Mean(Neighbors, bool),
    /// Ray-plane filter: at most `k` angular neighbours, within a support radius (metres).
    RayPlane(usize, Option<f64>),
    /// Statistical outlier removal.
    Sor(usize, f64),
    /// Radius outlier removal.
    Ror(f64, usize),
    /// Normals.
    Normals(Neighbors),
    /// Covariances.
    Covariances(usize),
}

fn bad(flag: &str, value: &str, what: &str) -> anyhow::Error {
    anyhow::Error::new(BadInput(format!("{flag} {value}: {what}")))
}

fn lengths(flag: &str, value: &str, n: usize) -> Result<Vec<f64>> {
    let parts: Vec<&str> = value.split(',').collect();
    if parts.len() != n {
        return Err(bad(
            flag,
            value,
            &format!("expected {n} comma-separated lengths"),
        ));
    }
    parts
        .iter()
        .map(|p| parse_length(p).map_err(|e| bad(flag, value, &e.to_string())))
        .collect()
}

fn positive_length(flag: &str, value: &str) -> Result<f64> {
    let v = lengths(flag, value, 1)?[0];
    if v <= 0.0 {
        return Err(bad(flag, value, "must be positive"));
    }
    Ok(v)
}

fn count(flag: &str, value: &str) -> Result<usize> {
    match value.trim().parse::<usize>() {
        Ok(k) if k >= 1 => Ok(k),
        _ => Err(bad(flag, value, "expected a whole number of at least 1")),
    }
}

fn neighbors(flag: &str, value: &str) -> Result<Neighbors> {
    let Some(radius) = value.strip_prefix('r') else {
        return Ok(Neighbors::Knn(count(flag, value)?));
    };
    match radius.split_once(',') {
        Some((r, max)) => Ok(Neighbors::Hybrid(
            positive_length(flag, r)?,
            count(flag, max)?,
        )),
        None => Ok(Neighbors::Radius(positive_length(flag, radius)?)),
    }
}

fn pair<A, B>(
    flag: &str,
    value: &str,
    a: impl Fn(&str) -> Result<A>,
    b: impl Fn(&str) -> Result<B>,
) -> Result<(A, B)> {
    let (x, y) = value
        .split_once(',')
        .ok_or_else(|| bad(flag, value, "expected two comma-separated values"))?;
    Ok((a(x)?, b(y)?))
}

fn ratio(flag: &str, value: &str) -> Result<f64> {
    match value.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(bad(flag, value, "expected a positive number")),
    }
}

/// The step flags, as clap ids (the long flag without `--`; see `FilterArgs`).
pub const STEP_FLAGS: [&str; 15] = [
    "crop-box",
    "crop-range",
    "remove-plane",
    "largest-cluster",
    "voxel",
    "voxel-o3d",
    "uniform",
    "random",
    "mean",
    "mean-normal",
    "ray-plane",
    "sor",
    "ror",
    "normals",
    "covariances",
];

/// The step flags and their values in the order they appear on the command line.
pub fn ordered(matches: &clap::ArgMatches) -> Vec<(String, String)> {
    let mut found: Vec<(usize, String, String)> = Vec::new();
    for id in STEP_FLAGS {
        if let (Some(indices), Some(values)) =
            (matches.indices_of(id), matches.get_many::<String>(id))
        {
            found.extend(
                indices
                    .zip(values)
                    .map(|(i, v)| (i, id.to_string(), v.clone())),
            );
        }
    }
    found.sort_by_key(|(i, _, _)| *i);
    found.into_iter().map(|(_, id, v)| (id, v)).collect()
}

/// Parses `(flag, value)` pairs (flags without `--`), in the order given, each with its text as written.
///
/// # Errors
/// A [`BadInput`] naming the flag and value that are wrong.
pub fn parse_steps(pairs: &[(String, String)]) -> Result<Vec<(String, Step)>> {
    let mut steps = Vec::new();
    for (flag, value) in pairs {
        let flag = format!("--{flag}");
        let flag = flag.as_str();
        let value = value.as_str();
        let step = match flag {
            "--crop-box" => {
                let v = lengths(flag, value, 6)?;
                if (0..3).any(|k| v[k] > v[k + 3]) {
                    return Err(bad(flag, value, "a minimum is larger than its maximum"));
                }
                Step::CropBox([v[0], v[1], v[2], v[3], v[4], v[5]])
            }
            "--crop-range" => {
                let v = lengths(flag, value, 2)?;
                if v[0] < 0.0 || v[0] > v[1] {
                    return Err(bad(flag, value, "expected 0 <= MIN <= MAX"));
                }
                Step::CropRange(v[0], v[1])
            }
            "--remove-plane" => Step::RemovePlane(positive_length(flag, value)?),
            "--largest-cluster" => Step::LargestCluster(positive_length(flag, value)?),
            "--voxel" => Step::Voxel(positive_length(flag, value)?, false),
            "--voxel-o3d" => Step::Voxel(positive_length(flag, value)?, true),
            "--uniform" => Step::Uniform(count(flag, value)?),
            "--random" => {
                let (fraction, seed) = match value.split_once(',') {
                    Some((f, s)) => (
                        f,
                        s.trim()
                            .parse::<u64>()
                            .map_err(|_| bad(flag, value, "the seed must be a whole number"))?,
                    ),
                    None => (value, 0),
                };
                let fraction = ratio(flag, fraction)?;
                if fraction > 1.0 {
                    return Err(bad(flag, value, "the fraction must be in (0, 1]"));
                }
                Step::Random(fraction, seed)
            }
            "--mean" => Step::Mean(neighbors(flag, value)?, false),
            "--mean-normal" => Step::Mean(neighbors(flag, value)?, true),
            "--ray-plane" => {
                let (k, radius) = match value.split_once(',') {
                    Some((k, r)) => match r.strip_prefix('r') {
                        Some(r) => (k, Some(positive_length(flag, r)?)),
                        None => return Err(bad(flag, value, "expected K or K,rLEN (49,r6mm)")),
                    },
                    None => (value, None),
                };
                let k = count(flag, k)?;
                if k < 5 {
                    return Err(bad(flag, value, "expected at least 5 neighbours"));
                }
                Step::RayPlane(k, radius)
            }
            "--sor" => {
                let (k, std) = pair(flag, value, |s| count(flag, s), |s| ratio(flag, s))?;
                Step::Sor(k, std)
            }
            "--ror" => {
                let (r, n) = pair(
                    flag,
                    value,
                    |s| positive_length(flag, s),
                    |s| count(flag, s),
                )?;
                Step::Ror(r, n)
            }
            "--normals" => Step::Normals(neighbors(flag, value)?),
            "--covariances" => Step::Covariances(count(flag, value)?),
            other => {
                return Err(anyhow::Error::new(BadInput(format!(
                    "unknown step `{other}`; see `cellscan filter --help`"
                ))));
            }
        };
        steps.push((format!("{flag} {value}"), step));
    }
    Ok(steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Vec<Step>> {
        parse_labelled(s).map(|v| v.into_iter().map(|(_, step)| step).collect())
    }

    fn parse_labelled(s: &str) -> Result<Vec<(String, Step)>> {
        let words: Vec<&str> = s.split_whitespace().collect();
        let pairs: Vec<(String, String)> = words
            .chunks(2)
            .map(|c| {
                (
                    c[0].trim_start_matches('-').to_string(),
                    c.get(1).unwrap_or(&"").to_string(),
                )
            })
            .collect();
        parse_steps(&pairs)
    }

    #[test]
    fn steps_keep_their_order_and_units() {
        let steps = parse("--voxel 2mm --mean 10 --sor 20,2.0 --normals r5mm,30 --crop-box -0.3,-0.3,0.2,0.3,0.3,90cm --ray-plane 49,r6mm --ray-plane 25").unwrap();
        assert_eq!(steps[0], Step::Voxel(0.002, false));
        assert_eq!(steps[1], Step::Mean(Neighbors::Knn(10), false));
        assert_eq!(steps[2], Step::Sor(20, 2.0));
        assert_eq!(steps[3], Step::Normals(Neighbors::Hybrid(0.005, 30)));
        assert_eq!(steps[4], Step::CropBox([-0.3, -0.3, 0.2, 0.3, 0.3, 0.9]));
        assert_eq!(steps[5], Step::RayPlane(49, Some(0.006)));
        assert_eq!(steps[6], Step::RayPlane(25, None));
        assert_eq!(parse_labelled("--sor 20,2.0").unwrap()[0].0, "--sor 20,2.0");
    }

    #[test]
    fn every_step_flag_is_an_argument_of_filter() {
        use clap::CommandFactory;
        let cmd = crate::args::Cli::command();
        let filter = cmd.find_subcommand("filter").unwrap();
        for id in STEP_FLAGS {
            assert!(filter.get_arguments().any(|a| a.get_id() == id), "{id}");
        }
    }

    #[test]
    fn bad_steps_name_the_flag() {
        for s in [
            "--voxel 0",
            "--voxel -2mm",
            "--voxel nothing",
            "--sor 20",
            "--mean 0",
            "--frobnicate 3",
            "--crop-box 1,1,1,0,0,0",
            "--random 2",
            "--ray-plane 4",
            "--ray-plane 49,6mm",
            "--ray-plane 49,r0",
        ] {
            let err = parse(s).unwrap_err();
            assert!(err.is::<BadInput>(), "{s}");
            assert!(
                err.to_string()
                    .contains(s.split_whitespace().next().unwrap()),
                "{s}: {err}"
            );
        }
    }
}
