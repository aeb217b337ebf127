//! The physics layout's command-line options (`--torque-points`, `--gears`,
//! `--extended-physics`), declared once for both binaries (the `clap` feature).

use crate::physics_vector::PhysicsLayout;

/// The physics vector's layout options.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct LayoutArgs {
    /// Torque-curve points in the physics vector.
    #[arg(long, default_value_t = PhysicsLayout::default().torque_points)]
    pub torque_points: usize,
    /// Forward gears in the physics vector.
    #[arg(long, default_value_t = PhysicsLayout::default().gears)]
    pub gears: usize,
    /// Append the properties beyond the paper's vector that change motion (final ratio, drag,
    /// brake torques, steer setting, gear switch time, track width, tyre friction).
    #[arg(long)]
    pub extended_physics: bool,
}

impl From<LayoutArgs> for PhysicsLayout {
    fn from(a: LayoutArgs) -> Self {
        PhysicsLayout {
            torque_points: a.torque_points,
            gears: a.gears,
            extended: a.extended_physics,
        }
    }
}
