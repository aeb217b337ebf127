//! `mvcollect vehicles`: list a vehicle set as a table or JSON, or check a vehicle file.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use serde::Serialize;

use mvdata_schemas::catalogue::check_profiles;
use mvdata_schemas::coverage::{Outside, Span};
use mvdata_schemas::{PhysicsLayout, VehicleProfile, VehicleSet};
use mvdata_sim::probe::{Oracle, Probe, probe};

/// The JSON document of `mvcollect vehicles --json`.
#[derive(Debug, Serialize)]
pub struct VehicleListing<'a> {
    pub vehicle_set: String,
    pub torque_points: usize,
    pub gears: usize,
    pub dimension_names: Vec<String>,
    pub vehicles: Vec<VehicleEntry<'a>>,
}

/// One vehicle of the listing.
#[derive(Debug, Serialize)]
pub struct VehicleEntry<'a> {
    pub id: &'a str,
    pub role: &'static str,
    pub power_to_mass_w_per_kg: f64,
    pub profile: &'a VehicleProfile,
    pub physics_vector: Vec<f64>,
    pub physics_mask: Vec<u8>,
    /// What the profile predicts of the expert's driving (`mvdata_sim::probe`).
    pub oracle: Oracle,
    /// The expert's launch and braking onset on the canonical road.
    pub probe: Probe,
    /// With `--within SET`: the dimensions outside that set's range.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub outside: Option<Vec<Outside>>,
}

/// Builds the listing of a set (fails if a profile does not fit the layout); with `within`,
/// each vehicle's dimensions outside that span.
pub fn listing<'a>(
    set: &VehicleSet,
    profiles: &'a [VehicleProfile],
    layout: PhysicsLayout,
    within: Option<&Span>,
) -> Result<VehicleListing<'a>> {
    let vehicles = profiles
        .iter()
        .map(|p| {
            let v = layout.vector(p)?;
            Ok(VehicleEntry {
                id: &p.id,
                role: p.role.as_str(),
                power_to_mass_w_per_kg: p.power_to_mass_w_per_kg(),
                profile: p,
                physics_vector: v.values,
                physics_mask: v.mask,
                oracle: Oracle::of(p),
                probe: probe(p),
                outside: within.map(|span| span.outside(p, layout)).transpose()?,
            })
        })
        .collect::<Result<Vec<_>, mvdata_schemas::ProfileError>>()?;
    Ok(VehicleListing {
        vehicle_set: set.to_string(),
        torque_points: layout.torque_points,
        gears: layout.gears,
        dimension_names: layout.names(),
        vehicles,
    })
}

/// Writes the human-readable table.
pub fn write_table(out: &mut impl Write, profiles: &[VehicleProfile]) -> std::io::Result<()> {
    writeln!(
        out,
        "{:<36} {:<8} {:>8} {:>20} {:>7} {:>6}",
        "id", "role", "mass_kg", "extent_m (l x w x h)", "W/kg", "gears"
    )?;
    for p in profiles {
        let e = &p.extent;
        writeln!(
            out,
            "{:<36} {:<8} {:>8.0} {:>20} {:>7.0} {:>6}",
            p.id,
            p.role.as_str(),
            p.mass_kg,
            format!("{:.2} x {:.2} x {:.2}", e.length_m, e.width_m, e.height_m),
            p.power_to_mass_w_per_kg(),
            p.gears.len()
        )?;
    }
    Ok(())
}

/// The `--within` report: per vehicle, the dimensions outside the span, with the span's range.
pub fn write_outside(
    out: &mut impl Write,
    profiles: &[VehicleProfile],
    within: &str,
    span: &Span,
    layout: PhysicsLayout,
) -> Result<()> {
    let mut inside = 0;
    for p in profiles {
        let outside = span.outside(p, layout)?;
        if outside.is_empty() {
            inside += 1;
            continue;
        }
        writeln!(
            out,
            "{}: {} dimension(s) outside {within}",
            p.id,
            outside.len()
        )?;
        for o in &outside {
            match o.range {
                Some((lo, hi)) => writeln!(
                    out,
                    "  {:<28} {:>10.3}  ({within}: {lo:.3} to {hi:.3})",
                    o.dimension, o.value
                )?,
                None => writeln!(
                    out,
                    "  {:<28} {:>10.3}  (no vehicle of {within} has it)",
                    o.dimension, o.value
                )?,
            }
        }
    }
    writeln!(
        out,
        "{inside} of {} vehicle(s) within {within} in every one of the {} dimensions",
        profiles.len(),
        layout.len()
    )?;
    Ok(())
}

/// `--check FILE`: prints every error to stderr; Ok(false) when the file has errors.
pub fn check_file(path: &Path, layout: PhysicsLayout) -> Result<bool> {
    let text = fs_err::read_to_string(path).context("reading the vehicle file")?;
    let name = path.display().to_string();
    match check_profiles(&text, &name) {
        Ok(profiles) => {
            let mut ok = true;
            for p in &profiles {
                if let Err(e) = layout.vector(p) {
                    eprintln!("error: {name}: {}", mvdata_schemas::error_chain(&e));
                    ok = false;
                }
            }
            if ok {
                eprintln!("{name}: {} valid vehicle profile(s)", profiles.len());
            }
            Ok(ok)
        }
        Err(errors) => {
            for e in &errors {
                eprintln!("error: {}", mvdata_schemas::error_chain(e));
            }
            eprintln!("{name}: {} error(s)", errors.len());
            Ok(false)
        }
    }
}
