//! A seeded synthetic hand-eye set-up, the protocol of `../shared/bench/peer_bench.py --mode handeye`
//! (README "Hand-eye"): random X, stations on a sphere cap looking at the target, noise on the
//! camera's target poses (rotation `exp([n]x) R`, translation `+ N(0, σ²)`).

use cellscan_calib::{Mount, Station};
use cellscan_geom::{Iso3, Quat, Rot3, Vec3};
use nalgebra::{Translation3, Unit};
use std::f64::consts::PI;

/// SplitMix64 with uniform and Gaussian draws.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    pub fn normal(&mut self) -> f64 {
        // Box-Muller.
        let u1 = self.uniform(f64::MIN_POSITIVE, 1.0);
        let u2 = self.uniform(0.0, 1.0);
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
    pub fn normal3(&mut self, sigma: f64) -> Vec3 {
        Vec3::new(self.normal(), self.normal(), self.normal()) * sigma
    }
}

/// A synthetic calibration problem with its truth.
pub struct Setup {
    pub stations: Vec<Station>,
    /// `flange_from_camera` (eye-in-hand) or `base_from_camera` (eye-to-hand).
    pub x: Iso3,
    /// `base_from_target` (eye-in-hand) or `flange_from_target` (eye-to-hand).
    pub y: Iso3,
}

/// Noise on the target poses: rotation in degrees, translation in metres.
#[derive(Clone, Copy)]
pub struct Noise {
    pub rot_deg: f64,
    pub trans_m: f64,
}

/// The bench's noise: 0.1 deg and 0.5 mm.
pub const BENCH_NOISE: Noise = Noise {
    rot_deg: 0.1,
    trans_m: 0.0005,
};

fn look_at(eye: Vec3, target: Vec3, roll: f64) -> Iso3 {
    let z = (target - eye).normalize();
    let helper = if z.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let x = helper.cross(&z).normalize();
    let y = z.cross(&x);
    let r = Rot3::from_basis_unchecked(&[x, y, z]) * Rot3::from_axis_angle(&Vec3::z_axis(), roll);
    Iso3::from_parts(Translation3::from(eye), Quat::from_rotation_matrix(&r))
}

pub fn add_noise(rng: &mut Rng, pose: &Iso3, noise: Noise) -> Iso3 {
    let n = rng.normal3(noise.rot_deg.to_radians());
    let r = Quat::from_scaled_axis(n) * pose.rotation;
    let t = pose.translation.vector + rng.normal3(noise.trans_m);
    Iso3::from_parts(Translation3::from(t), r)
}

/// `n` stations of an eye-in-hand set-up (the bench's ranges, in metres).
pub fn eye_in_hand(seed: u64, n: usize, noise: Noise) -> Setup {
    let mut rng = Rng::new(seed);
    let d = |r: &mut Rng| r.uniform(-30.0, 30.0).to_radians();
    let rx = Rot3::from_euler_angles(d(&mut rng), d(&mut rng), d(&mut rng));
    let tx = Vec3::new(
        rng.uniform(-0.08, 0.08),
        rng.uniform(-0.08, 0.08),
        rng.uniform(0.05, 0.15),
    );
    let x = Iso3::from_parts(Translation3::from(tx), Quat::from_rotation_matrix(&rx));
    let y = Iso3::from_parts(
        Translation3::new(
            rng.uniform(0.5, 0.8),
            rng.uniform(-0.2, 0.2),
            rng.uniform(0.0, 0.1),
        ),
        Quat::from_axis_angle(&Vec3::z_axis(), rng.uniform(-1.0, 1.0) * PI),
    );
    let centre = y.translation.vector;
    let stations = (0..n)
        .map(|_| {
            let radius = rng.uniform(0.35, 0.6);
            let tilt = rng.uniform(0.0, 40.0).to_radians();
            let azimuth = rng.uniform(-PI, PI);
            let dir = Vec3::new(
                tilt.sin() * azimuth.cos(),
                tilt.sin() * azimuth.sin(),
                tilt.cos(),
            );
            let aim = centre + rng.normal3(0.03);
            let base_from_camera = look_at(centre + dir * radius, aim, rng.uniform(-PI, PI));
            let camera_from_target = base_from_camera.inverse() * y;
            Station {
                base_from_flange: base_from_camera * x.inverse(),
                camera_from_target: add_noise(&mut rng, &camera_from_target, noise),
            }
        })
        .collect();
    Setup { stations, x, y }
}

/// `n` stations of an eye-to-hand set-up: a fixed camera, a target on the flange shown to it.
pub fn eye_to_hand(seed: u64, n: usize, noise: Noise) -> Setup {
    let mut rng = Rng::new(seed);
    let base_from_camera = look_at(
        Vec3::new(
            rng.uniform(0.8, 1.2),
            rng.uniform(-0.3, 0.3),
            rng.uniform(0.8, 1.0),
        ),
        Vec3::new(0.5, 0.0, 0.3),
        rng.uniform(-PI, PI),
    );
    let flange_from_target = Iso3::new(
        Vec3::new(
            rng.uniform(-0.05, 0.05),
            rng.uniform(-0.05, 0.05),
            rng.uniform(0.05, 0.1),
        ),
        rng.normal3(0.3),
    );
    let stations = (0..n)
        .map(|_| {
            let axis = Unit::new_normalize(rng.normal3(1.0));
            let tilt = Quat::from_axis_angle(&axis, rng.uniform(0.0, 40.0).to_radians());
            // The target faces the camera (its z towards it), tilted and rolled.
            let facing = Quat::from_axis_angle(&Vec3::x_axis(), PI)
                * Quat::from_axis_angle(&Vec3::z_axis(), rng.uniform(-PI, PI));
            let camera_from_target = Iso3::from_parts(
                Translation3::new(
                    rng.uniform(-0.1, 0.1),
                    rng.uniform(-0.1, 0.1),
                    rng.uniform(0.4, 0.7),
                ),
                tilt * facing,
            );
            Station {
                base_from_flange: base_from_camera
                    * camera_from_target
                    * flange_from_target.inverse(),
                camera_from_target: add_noise(&mut rng, &camera_from_target, noise),
            }
        })
        .collect();
    Setup {
        stations,
        x: base_from_camera,
        y: flange_from_target,
    }
}

/// The set-up of `mount`.
pub fn setup(mount: Mount, seed: u64, n: usize, noise: Noise) -> Setup {
    match mount {
        Mount::EyeInHand => eye_in_hand(seed, n, noise),
        Mount::EyeToHand => eye_to_hand(seed, n, noise),
    }
}

/// `s` with an orientation error on every robot pose: `base_from_flange`'s rotation multiplied on
/// the left by `exp(n)`, `n ~ N(0, σ²)` per axis (the flange's position kept), as a robot's orientation
/// accuracy is stated.
pub fn with_robot_rotation_noise(mut s: Setup, seed: u64, rot_deg: f64) -> Setup {
    let mut rng = Rng::new(seed ^ 0x0B07);
    for st in &mut s.stations {
        let n = rng.normal3(rot_deg.to_radians());
        st.base_from_flange.rotation = Quat::from_scaled_axis(n) * st.base_from_flange.rotation;
    }
    s
}
