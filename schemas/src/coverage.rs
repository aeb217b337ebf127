//! Which physics dimensions of a vehicle lie outside the range a set of vehicles spans: what a
//! model conditioned on physics must extrapolate to (`mvcollect vehicles --within`, and the
//! wide sampler's guarantee that it spans the catalogue).

use serde::Serialize;

use crate::error::Result;
use crate::physics_vector::PhysicsLayout;
use crate::profile::VehicleProfile;

/// Per dimension of a layout, the lowest and highest value the set holds where the dimension
/// is real (not padding); `None` where no vehicle of the set has it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Span {
    pub names: Vec<String>,
    pub ranges: Vec<Option<(f64, f64)>>,
}

impl Span {
    /// The span of `profiles` in `layout`.
    pub fn of(profiles: &[VehicleProfile], layout: PhysicsLayout) -> Result<Span> {
        let names = layout.names();
        let mut ranges: Vec<Option<(f64, f64)>> = vec![None; names.len()];
        for p in profiles {
            let v = layout.vector(p)?;
            for (i, (x, m)) in v.values.iter().zip(&v.mask).enumerate() {
                if *m == 1 {
                    ranges[i] = Some(match ranges[i] {
                        Some((lo, hi)) => (lo.min(*x), hi.max(*x)),
                        None => (*x, *x),
                    });
                }
            }
        }
        Ok(Span { names, ranges })
    }

    /// The real dimensions of `profile` that lie outside the span.
    pub fn outside(&self, profile: &VehicleProfile, layout: PhysicsLayout) -> Result<Vec<Outside>> {
        let v = layout.vector(profile)?;
        Ok(v.values
            .iter()
            .zip(&v.mask)
            .zip(&self.ranges)
            .zip(&self.names)
            .filter(|(((_, m), _), _)| **m == 1)
            .filter_map(|(((x, _), range), name)| {
                let outside = range.is_none_or(|(lo, hi)| *x < lo || *x > hi);
                outside.then(|| Outside {
                    dimension: name.clone(),
                    value: *x,
                    range: *range,
                })
            })
            .collect())
    }
}

/// A dimension of a vehicle outside a set's span.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outside {
    pub dimension: String,
    pub value: f64,
    /// The set's lowest and highest value (`None`: no vehicle of the set has the dimension).
    pub range: Option<(f64, f64)>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::catalogue;

    fn get(id: &str) -> VehicleProfile {
        crate::catalogue_vehicle(id).unwrap().clone()
    }

    #[test]
    fn a_set_covers_its_own_vehicles_and_not_a_smaller_one() {
        let layout = PhysicsLayout::default().extended();
        let train: Vec<VehicleProfile> = catalogue()
            .iter()
            .filter(|p| p.role == crate::Role::Train)
            .cloned()
            .collect();
        let span = Span::of(&train, layout).unwrap();
        for p in &train {
            assert_eq!(span.outside(p, layout).unwrap(), vec![], "{}", p.id);
        }
        // The Microlino is smaller and lighter than every train vehicle.
        let out = span
            .outside(&get("vehicle.micro.microlino"), layout)
            .unwrap();
        let dims: Vec<&str> = out.iter().map(|o| o.dimension.as_str()).collect();
        for dim in [
            "extent.length_m",
            "mass_kg",
            "wheelbase_m",
            "max_steer_angle_deg",
        ] {
            assert!(dims.contains(&dim), "{dim} not in {dims:?}");
        }
        let mass = out.iter().find(|o| o.dimension == "mass_kg").unwrap();
        assert_eq!(mass.value, 513.0);
        assert!(mass.range.unwrap().0 > 513.0);
        // A set of one car does not have a fourth torque point: the firetruck's is outside.
        let one = Span::of(&[get("vehicle.audi.tt")], layout).unwrap();
        let out = one
            .outside(&get("vehicle.carlamotors.firetruck"), layout)
            .unwrap();
        let t3 = out.iter().find(|o| o.dimension == "torque[3].rpm").unwrap();
        assert_eq!(t3.range, None);
    }
}
