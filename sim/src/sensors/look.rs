//! How an episode's world looks: the sun (direction, height, strength), the sky, and the
//! palettes of the ground's surfaces, the buildings and the vehicles, drawn once per episode
//! from its seed (the same on every machine and for any number of workers) and recorded in the
//! episode's metadata. `Look::default()` is the fixed look of tests and calibration scenes.
//!
//! The camera's exposure and sensor noise are drawn too; they apply only when a rig asks for
//! them (`RigConfig::camera_noise`, an augmentation, off by default).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::geometry::Vec2;

/// One episode's look.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Look {
    /// Where the sun is, radians counter-clockwise from +x, and how high, radians.
    pub sun_azimuth_rad: f64,
    pub sun_elevation_rad: f64,
    /// How strongly the sun lights the faces turned to it (0: overcast).
    pub sun_strength: f64,
    /// The light every face gets.
    pub ambient: f64,
    pub sky_zenith: [u8; 3],
    pub sky_horizon: [u8; 3],
    pub road: [u8; 3],
    pub sidewalk: [u8; 3],
    pub ground: [u8; 3],
    pub bike_lane: [u8; 3],
    pub rail: [u8; 3],
    pub line_white: [u8; 3],
    pub line_yellow: [u8; 3],
    /// The buildings' base colour (each building's shade varies around it).
    pub building: [u8; 3],
    /// Salt of the vehicles' colours (each vehicle's follows from its id and this).
    pub vehicle_palette: u32,
    /// The camera's exposure gain and its noise, standard deviation in 8-bit levels.
    pub exposure: f64,
    pub noise_sigma: f64,
}

impl Default for Look {
    fn default() -> Look {
        Look {
            sun_azimuth_rad: Vec2::new(0.6, 0.8).heading(),
            sun_elevation_rad: 0.8,
            sun_strength: 0.45,
            ambient: 0.55,
            sky_zenith: [70, 120, 205],
            sky_horizon: [170, 200, 235],
            road: [72, 72, 78],
            sidewalk: [160, 158, 150],
            ground: [96, 116, 70],
            bike_lane: [120, 66, 62],
            rail: [112, 98, 86],
            line_white: [235, 235, 235],
            line_yellow: [235, 200, 40],
            building: [180, 160, 140],
            vehicle_palette: 0,
            exposure: 1.0,
            noise_sigma: 0.0,
        }
    }
}

/// `c` scaled by `k` per channel, each clamped to 0..=255.
fn scaled(c: [u8; 3], k: [f64; 3]) -> [u8; 3] {
    [0, 1, 2].map(|i| (c[i] as f64 * k[i]).round().clamp(0.0, 255.0) as u8)
}

impl Look {
    /// The look of an episode with `seed`: a sun anywhere round the sky from low (0.25 rad)
    /// to high, clear to overcast; sky, surfaces, buildings and vehicles shifted in tone and
    /// brightness around the default look; exposure 0.75-1.25 and noise 0-6 levels.
    pub fn draw(seed: u64) -> Look {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6c6f_6f6b_0000_0001);
        let d = Look::default();
        let tint = |spread: f64, rng: &mut ChaCha8Rng| {
            let brightness = rng.random_range(1.0 - spread..1.0 + spread);
            [0, 1, 2].map(|_| brightness * rng.random_range(1.0 - spread / 2.0..1.0 + spread / 2.0))
        };
        let overcast: f64 = rng.random_range(0.0..1.0);
        let sun_strength = 0.5 * (1.0 - overcast);
        let sky = tint(0.15, &mut rng);
        // An overcast sky is grey: its colours pulled toward their mean.
        let grey = |c: [u8; 3]| {
            let mean = (c[0] as f64 + c[1] as f64 + c[2] as f64) / 3.0;
            c.map(|x| (x as f64 + (mean - x as f64) * overcast * 0.8) as u8)
        };
        Look {
            sun_azimuth_rad: rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            sun_elevation_rad: rng.random_range(0.25..1.3),
            sun_strength,
            ambient: 1.0 - sun_strength,
            sky_zenith: grey(scaled(d.sky_zenith, sky)),
            sky_horizon: grey(scaled(d.sky_horizon, sky)),
            road: scaled(d.road, tint(0.2, &mut rng)),
            sidewalk: scaled(d.sidewalk, tint(0.15, &mut rng)),
            ground: scaled(d.ground, tint(0.25, &mut rng)),
            bike_lane: scaled(d.bike_lane, tint(0.15, &mut rng)),
            rail: scaled(d.rail, tint(0.15, &mut rng)),
            line_white: scaled(d.line_white, tint(0.06, &mut rng)),
            line_yellow: scaled(d.line_yellow, tint(0.08, &mut rng)),
            building: scaled(d.building, tint(0.3, &mut rng)),
            vehicle_palette: rng.random(),
            exposure: rng.random_range(0.75..1.25),
            noise_sigma: rng.random_range(0.0..6.0),
        }
    }

    /// The sun's horizontal direction (world frame), for shading side faces.
    pub fn sun(&self) -> Vec2 {
        Vec2::from_heading(self.sun_azimuth_rad)
    }

    /// The light of faces, worked out once for a frame (`Lighting::light`).
    pub fn lighting(&self) -> Lighting {
        Lighting {
            ambient: self.ambient,
            top: self.ambient + self.sun_strength * self.sun_elevation_rad.sin(),
            side_sun: self.sun() * (self.sun_strength * self.sun_elevation_rad.cos()),
        }
    }

    /// How lit a side face with outward normal `normal` is (a top or bottom: `None`).
    pub fn light(&self, normal: Option<Vec2>) -> f64 {
        self.lighting().light(normal)
    }

    /// The sky's colour `t` of the way from the horizon (0) to the zenith (1).
    pub fn sky(&self, t: f64) -> [u8; 3] {
        let t = t.clamp(0.0, 1.0);
        [0, 1, 2].map(|i| {
            let (a, b) = (self.sky_horizon[i] as f64, self.sky_zenith[i] as f64);
            (a + (b - a) * t) as u8
        })
    }

    /// Applies the exposure and the noise of frame `frame` to an RGB image (seeded per frame).
    pub fn expose(&self, rgb: &mut [u8], seed: u64, frame: u64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6e6f_6973_6500_0002);
        rng.set_stream(frame);
        // Uniform noise with the standard deviation asked for (sqrt(12) wide) in 256 steps,
        // eight a random `u64`, and the arithmetic in 1/65536 levels (an `f64` a value and
        // `round`, a libm call, made this 7 ms a view, three times this).
        const ONE: f64 = 65536.0;
        let gain = (self.exposure * ONE).round() as i32;
        let width = self.noise_sigma * 12f64.sqrt();
        let noise: [i32; 256] = std::array::from_fn(|b| {
            (((b as f64 + 0.5) / 256.0 - 0.5) * width * ONE).round() as i32
        });
        for chunk in rgb.chunks_mut(8) {
            let mut bits: u64 = rng.random();
            for px in chunk {
                // Rounded to the nearest level (halves up), within the levels.
                let x = (i32::from(*px) * gain + noise[(bits & 0xff) as usize] + 32768) >> 16;
                *px = x.clamp(0, 255) as u8;
                bits >>= 8;
            }
        }
    }
}

/// A look's light on faces, precomputed (the camera asks for it per pixel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lighting {
    ambient: f64,
    /// The light on a top or bottom face.
    top: f64,
    /// The sun's horizontal direction scaled by its strength on a vertical face.
    side_sun: Vec2,
}

impl Lighting {
    /// How lit a side face with outward normal `normal` is (a top or bottom: `None`).
    #[inline]
    pub fn light(&self, normal: Option<Vec2>) -> f64 {
        match normal {
            None => self.top,
            Some(n) => self.ambient + (n.x * self.side_sun.x + n.y * self.side_sun.y).max(0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_look_is_the_seeds_and_looks_differ_between_seeds() {
        assert_eq!(Look::draw(7), Look::draw(7));
        let looks: Vec<Look> = (0..50).map(Look::draw).collect();
        let distinct = |f: &dyn Fn(&Look) -> [u8; 3]| {
            looks
                .iter()
                .map(f)
                .collect::<std::collections::BTreeSet<_>>()
                .len()
        };
        assert!(distinct(&|l| l.road) > 40);
        assert!(distinct(&|l| l.sky_zenith) > 40);
        assert!(distinct(&|l| l.building) > 40);
        for l in &looks {
            assert!((0.25..1.3).contains(&l.sun_elevation_rad));
            assert!((0.75..1.25).contains(&l.exposure) && (0.0..6.0).contains(&l.noise_sigma));
            // A face to the sun is lit more than one away from it, never more than fully.
            let sun = l.sun();
            let lit = l.light(Some(sun));
            let away = l.light(Some(sun * -1.0));
            assert!(lit >= away && lit <= 1.0 + 1e-9 && away > 0.4, "{l:?}");
        }
        let azimuths: Vec<f64> = looks.iter().map(|l| l.sun_azimuth_rad).collect();
        assert!(azimuths.iter().any(|&a| a > 2.0) && azimuths.iter().any(|&a| a < -2.0));
    }

    #[test]
    fn exposure_and_noise_are_seeded_per_frame() {
        let look = Look {
            exposure: 1.2,
            noise_sigma: 4.0,
            ..Look::default()
        };
        let frame = |seed, n| {
            let mut rgb = vec![100u8; 3000];
            look.expose(&mut rgb, seed, n);
            rgb
        };
        assert_eq!(frame(1, 5), frame(1, 5));
        assert_ne!(frame(1, 5), frame(1, 6));
        let rgb = frame(1, 5);
        let mean = rgb.iter().map(|&x| x as f64).sum::<f64>() / rgb.len() as f64;
        let sd =
            (rgb.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / rgb.len() as f64).sqrt();
        assert!((mean - 120.0).abs() < 0.5, "{mean}");
        assert!((sd - 4.0).abs() < 0.4, "{sd}");
    }
}
