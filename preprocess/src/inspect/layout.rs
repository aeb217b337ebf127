//! The fixed parts of an episode's Rerun recording: the entity paths, the viewer's layout (the
//! blueprint), the static series names and class maps, and the road map.

use super::InspectError;
use super::style;

/// Entity paths (docs/inspection.md).
pub mod paths {
    pub const WORLD: &str = "world";
    pub const LANES: &str = "world/map/lanes";
    pub const JUNCTIONS: &str = "world/map/junctions";
    pub const EGO: &str = "world/ego";
    pub const EGO_BOX: &str = "world/ego/box";
    pub const LIDAR: &str = "world/ego/lidar";
    pub const PLAN: &str = "world/ego/plan";
    pub const AIM: &str = "world/ego/aim_point";
    pub const POLICY: &str = "world/ego/policy_waypoints";
    pub const ROUTE: &str = "world/ego/route";
    pub const TARGETS: &str = "world/ego/target_points";
    pub const WAYPOINTS: &str = "world/ego/waypoints";
    pub const VEHICLES: &str = "world/actors/vehicles";
    pub const LIGHTS: &str = "world/actors/traffic_lights";
    pub const RGB: &str = "camera/rgb";
    pub const DEPTH: &str = "camera/depth";
    pub const SEMANTIC: &str = "camera/semantic";
    pub const BEV_GRID: &str = "bev/grid";
    pub const BEV_IMAGE: &str = "bev/image";
    pub const BEV_SEMANTIC: &str = "bev/semantic";
    pub const BEV_WAYPOINTS: &str = "bev/image/waypoints";
    pub const BEV_TARGET: &str = "bev/image/target_point";
    pub const SPEED: &str = "plots/speed/speed_mps";
    pub const TARGET_SPEED: &str = "plots/speed/target_speed_mps";
    pub const SPEED_LIMIT: &str = "plots/speed/speed_limit_mps";
    pub const THROTTLE: &str = "plots/control/throttle";
    pub const STEER: &str = "plots/control/steer";
    pub const BRAKE: &str = "plots/control/brake";
    pub const GEAR: &str = "plots/gear";
    pub const RPM: &str = "plots/engine_rpm";
    pub const PHYSICS: &str = "vehicle/physics";
    pub const INFRACTIONS: &str = "episode/infractions";
    pub const SUMMARY: &str = "episode/summary";
}

/// The viewer's layout: camera views and the 3D world on the left, plots and texts on the right.
pub fn blueprint() -> rerun::blueprint::Blueprint {
    use rerun::blueprint::{
        Blueprint, Horizontal, Spatial2DView, Spatial3DView, Tabs, TextDocumentView, TextLogView,
        TimeSeriesView, Vertical,
    };
    let left = Vertical::new([
        Spatial2DView::new("camera").with_origin(paths::RGB).into(),
        Horizontal::new([
            Spatial2DView::new("depth").with_origin(paths::DEPTH).into(),
            Spatial2DView::new("semantics")
                .with_origin(paths::SEMANTIC)
                .into(),
        ])
        .into(),
        Horizontal::new([
            Spatial3DView::new("world").with_origin(paths::WORLD).into(),
            Spatial2DView::new("BEV LiDAR")
                .with_origin("bev/image")
                .into(),
            Spatial2DView::new("BEV labels")
                .with_origin(paths::BEV_SEMANTIC)
                .into(),
        ])
        .with_column_shares([2.0, 1.0, 1.0])
        .into(),
    ])
    .with_row_shares([1.0, 1.0, 2.0]);
    let right = Vertical::new([
        TimeSeriesView::new("speed")
            .with_origin("plots/speed")
            .into(),
        TimeSeriesView::new("control")
            .with_origin("plots/control")
            .into(),
        Horizontal::new([
            TimeSeriesView::new("gear").with_origin(paths::GEAR).into(),
            TimeSeriesView::new("engine rpm")
                .with_origin(paths::RPM)
                .into(),
        ])
        .into(),
        Tabs::new([
            TextDocumentView::new("vehicle physics")
                .with_origin(paths::PHYSICS)
                .into(),
            TextLogView::new("infractions")
                .with_origin(paths::INFRACTIONS)
                .into(),
            TextDocumentView::new("summary")
                .with_origin(paths::SUMMARY)
                .into(),
        ])
        .into(),
    ]);
    Blueprint::new(Horizontal::new([left.into(), right.into()]).with_column_shares([3.0, 2.0]))
}

/// The static parts: the world's axes, the class maps and the plots' series names.
pub fn log_statics(rec: &rerun::RecordingStream) -> Result<(), InspectError> {
    let r = InspectError::rerun;
    rec.log_static(paths::WORLD, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
        .map_err(r)?;
    rec.log_static(paths::SEMANTIC, &style::semantic_classes())
        .map_err(r)?;
    rec.log_static(paths::BEV_SEMANTIC, &style::bev_semantic_classes())
        .map_err(r)?;
    let series = [
        (paths::SPEED, "speed (m/s)"),
        (paths::TARGET_SPEED, "target speed (m/s)"),
        (paths::SPEED_LIMIT, "speed limit (m/s)"),
        (paths::THROTTLE, "throttle"),
        (paths::STEER, "steer (+ left)"),
        (paths::BRAKE, "brake"),
        (paths::GEAR, "gear"),
        (paths::RPM, "engine rpm"),
    ];
    for (path, name) in series {
        rec.log_static(path, &rerun::SeriesLines::new().with_names([name]))
            .map_err(r)?;
    }
    Ok(())
}

/// The road map's lanes and junction outlines, once.
pub fn log_road(
    rec: &rerun::RecordingStream,
    lines: &super::RoadLines,
) -> Result<(), InspectError> {
    let strips = |polylines: &[Vec<[f32; 2]>]| {
        polylines
            .iter()
            .map(|l| l.iter().map(|p| [p[0], p[1], 0.0]).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    };
    rec.log_static(
        paths::LANES,
        &rerun::LineStrips3D::new(strips(&lines.lanes))
            .with_colors([rerun::Color::from_rgb(150, 150, 150)])
            .with_radii([rerun::Radius::new_ui_points(1.0)]),
    )
    .map_err(InspectError::rerun)?;
    rec.log_static(
        paths::JUNCTIONS,
        &rerun::LineStrips3D::new(strips(&lines.junctions))
            .with_colors([rerun::Color::from_rgb(90, 90, 90)])
            .with_radii([rerun::Radius::new_ui_points(1.0)]),
    )
    .map_err(InspectError::rerun)
}
