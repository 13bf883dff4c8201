//! Materials and lighting for synthetic scenes: light and dark wood, white and black laminate, birch
//! veneer with procedural grain, painted colours, metal legs; one or two directional lights plus
//! ambient, Lambert diffuse with a Blinn–Phong highlight. The detector never sees these choices: they
//! exist so that a method tuned on the generator is not tuned *to* it.

use crate::geometry::{Point3, Vector3, det};
use crate::rng::Pcg32;

/// A surface material.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Base albedo, linear-ish RGB in [0, 1].
    pub albedo: [f32; 3],
    /// Wood grain: stripes along `direction` (model frame) of `frequency` per metre, `amount` in [0, 1].
    pub grain: Option<Grain>,
    /// Specular strength in [0, 1].
    pub specular: f32,
    /// Blinn–Phong exponent.
    pub shininess: f32,
}

/// Procedural wood grain.
#[derive(Debug, Clone, PartialEq)]
pub struct Grain {
    /// Model-frame direction across the stripes.
    pub direction: Vector3,
    /// Stripes per metre.
    pub frequency: f64,
    /// Darkening of the dark stripes, in [0, 1].
    pub amount: f32,
    /// Noise seed.
    pub seed: u32,
}

/// The kinds of surface the generator draws from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Finish {
    /// Pale wood (pine, oak).
    LightWood,
    /// Dark wood (walnut, black-brown).
    DarkWood,
    /// White laminate.
    WhiteLaminate,
    /// Black laminate.
    BlackLaminate,
    /// Birch veneer with visible grain.
    BirchVeneer,
    /// A painted colour.
    Painted,
    /// Brushed metal (legs).
    Metal,
}

impl Material {
    /// A random material of the given finish, with jittered colour and grain.
    pub fn random(finish: Finish, rng: &mut Pcg32) -> Self {
        let j = |rng: &mut Pcg32, c: [f32; 3], a: f32| {
            c.map(|v| (v * (1.0 + rng.uniform(-a as f64, a as f64) as f32)).clamp(0.0, 1.0))
        };
        let grain = |rng: &mut Pcg32, amount: f32| {
            let axis = [Vector3::x(), Vector3::z(), Vector3::y()][rng.below(3) as usize];
            Some(Grain {
                direction: axis,
                frequency: rng.uniform(40.0, 160.0),
                amount,
                seed: rng.next_u32(),
            })
        };
        match finish {
            Finish::LightWood => Self {
                albedo: j(rng, [0.78, 0.62, 0.42], 0.12),
                grain: grain(rng, 0.18),
                specular: 0.08,
                shininess: 12.0,
            },
            Finish::DarkWood => Self {
                albedo: j(rng, [0.28, 0.19, 0.13], 0.2),
                grain: grain(rng, 0.25),
                specular: 0.15,
                shininess: 20.0,
            },
            Finish::WhiteLaminate => Self {
                albedo: j(rng, [0.9, 0.9, 0.88], 0.05),
                grain: None,
                specular: 0.25,
                shininess: 40.0,
            },
            Finish::BlackLaminate => Self {
                albedo: j(rng, [0.07, 0.07, 0.075], 0.3),
                grain: None,
                specular: 0.3,
                shininess: 50.0,
            },
            Finish::BirchVeneer => Self {
                albedo: j(rng, [0.86, 0.74, 0.56], 0.08),
                grain: grain(rng, 0.3),
                specular: 0.1,
                shininess: 16.0,
            },
            Finish::Painted => {
                let c = [
                    rng.uniform(0.1, 0.9) as f32,
                    rng.uniform(0.1, 0.9) as f32,
                    rng.uniform(0.1, 0.9) as f32,
                ];
                Self {
                    albedo: c,
                    grain: None,
                    specular: 0.2,
                    shininess: 30.0,
                }
            }
            Finish::Metal => Self {
                albedo: j(rng, [0.6, 0.61, 0.63], 0.15),
                grain: None,
                specular: 0.6,
                shininess: 60.0,
            },
        }
    }

    /// The albedo at a model-frame point (grain applied).
    pub fn albedo_at(&self, p: &Point3) -> [f32; 3] {
        let Some(g) = &self.grain else {
            return self.albedo;
        };
        let s = p.coords.dot(&g.direction) * g.frequency;
        // Ring-like stripes warped by low-frequency noise.
        let warp = 2.5 * value_noise(p.x * 9.0, p.y * 9.0, p.z * 9.0, g.seed);
        let stripe = 0.5 + 0.5 * det::sin(s + warp * std::f64::consts::PI);
        let fine = value_noise(p.x * 300.0, p.y * 300.0, p.z * 300.0, g.seed ^ 0x9e37);
        let dark = g.amount * (stripe.powi(3) as f32) + 0.05 * fine as f32;
        self.albedo.map(|v| v * (1.0 - dark))
    }
}

/// A directional light in the camera frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Light {
    /// Unit direction from the surface towards the light, camera frame.
    pub towards: Vector3,
    /// RGB intensity.
    pub colour: [f32; 3],
}

/// One or two lights plus ambient.
#[derive(Debug, Clone, PartialEq)]
pub struct Lighting {
    /// Ambient RGB.
    pub ambient: [f32; 3],
    /// Directional lights.
    pub lights: Vec<Light>,
}

impl Lighting {
    /// Random lighting: mostly from above (the scene's up is `up_cam`, camera frame), warm or cool.
    pub fn random(up_cam: &Vector3, rng: &mut Pcg32) -> Self {
        let n = 1 + rng.below(2) as usize;
        let tint = |rng: &mut Pcg32| {
            let warm = rng.uniform(-0.12, 0.12) as f32;
            [1.0 + warm, 1.0, 1.0 - warm]
        };
        let lights = (0..n)
            .map(|i| {
                let dir = Vector3::new(rng.uniform(-1.0, 1.0), 0.0, rng.uniform(-1.2, 0.3));
                let towards = (dir + up_cam * rng.uniform(0.4, 2.0)).normalize();
                let k = if i == 0 {
                    rng.uniform(0.6, 1.0)
                } else {
                    rng.uniform(0.2, 0.5)
                } as f32;
                Light {
                    towards,
                    colour: tint(rng).map(|c| c * k),
                }
            })
            .collect();
        let a = rng.uniform(0.15, 0.45) as f32;
        Self {
            ambient: tint(rng).map(|c| c * a),
            lights,
        }
    }

    /// Lambert + Blinn–Phong radiance of a surface with unit normal `n` (facing the viewer) seen
    /// along unit `view` (from the surface towards the camera).
    pub fn shade(&self, m: &Material, albedo: [f32; 3], n: &Vector3, view: &Vector3) -> [f32; 3] {
        let mut out = [0.0f32; 3];
        for k in 0..3 {
            out[k] = albedo[k] * self.ambient[k];
        }
        for l in &self.lights {
            let ndl = n.dot(&l.towards).max(0.0) as f32;
            let h = (l.towards + view).normalize();
            let spec = if ndl > 0.0 {
                m.specular
                    * crate::geometry::det::pow(n.dot(&h).max(0.0), m.shininess as f64) as f32
            } else {
                0.0
            };
            for k in 0..3 {
                out[k] += l.colour[k] * (albedo[k] * ndl + spec);
            }
        }
        out
    }
}

/// Smooth value noise in [-1, 1] from an integer hash (deterministic on every target).
pub fn value_noise(x: f64, y: f64, z: f64, seed: u32) -> f64 {
    let (xi, yi, zi) = (x.floor(), y.floor(), z.floor());
    let (fx, fy, fz) = (x - xi, y - yi, z - zi);
    let s = |t: f64| t * t * (3.0 - 2.0 * t);
    let (sx, sy, sz) = (s(fx), s(fy), s(fz));
    let h =
        |dx: i64, dy: i64, dz: i64| lattice(xi as i64 + dx, yi as i64 + dy, zi as i64 + dz, seed);
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let x00 = lerp(h(0, 0, 0), h(1, 0, 0), sx);
    let x10 = lerp(h(0, 1, 0), h(1, 1, 0), sx);
    let x01 = lerp(h(0, 0, 1), h(1, 0, 1), sx);
    let x11 = lerp(h(0, 1, 1), h(1, 1, 1), sx);
    lerp(lerp(x00, x10, sy), lerp(x01, x11, sy), sz)
}

fn lattice(x: i64, y: i64, z: i64, seed: u32) -> f64 {
    let mut h = (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (z as u64).wrapping_mul(0x1656_67B1_9E37_79F9)
        ^ (seed as u64).wrapping_mul(0x27D4_EB2F_1656_67C5);
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 32;
    (h >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_noise_is_bounded_and_continuous() {
        let mut prev = value_noise(0.0, 0.3, 0.7, 5);
        for i in 1..2000 {
            let v = value_noise(i as f64 * 0.001, 0.3, 0.7, 5);
            assert!((-1.0..=1.0).contains(&v));
            assert!((v - prev).abs() < 0.02, "jump at {i}");
            prev = v;
        }
    }

    #[test]
    fn a_light_behind_the_surface_leaves_only_ambient() {
        let m = Material {
            albedo: [0.5; 3],
            grain: None,
            specular: 0.5,
            shininess: 10.0,
        };
        let l = Lighting {
            ambient: [0.2; 3],
            lights: vec![Light {
                towards: Vector3::new(0.0, 0.0, 1.0),
                colour: [1.0; 3],
            }],
        };
        let back = l.shade(
            &m,
            m.albedo,
            &Vector3::new(0.0, 0.0, -1.0),
            &Vector3::new(0.0, 0.0, -1.0),
        );
        assert!((back[0] - 0.1).abs() < 1e-6);
        let front = l.shade(
            &m,
            m.albedo,
            &Vector3::new(0.0, 0.0, 1.0),
            &Vector3::new(0.0, 0.0, 1.0),
        );
        assert!((front[0] - (0.1 + 0.5 + 0.5)).abs() < 1e-5);
    }
}
