//! What episodes and samples share on screen: the BEV grid as a tensor and as a colour image
//! (with ego-frame points drawn on it), the semantic classes, and colours.

use mvdata_schemas::carla::{BEV_CLASSES, SEMANTIC_CLASSES, SemanticClass};

pub use mvdata_schemas::bev::BEV_CELLS;
use mvdata_schemas::bev::{BEV_CELLS_PER_M, BEV_HALF_EXTENT_M, BEV_MAX_COUNT};

const BEV_CELL_M: f32 = (1.0 / BEV_CELLS_PER_M) as f32;

/// The BEV grid, channel-major `[2][256][256]` (row 0 front, column 0 left), as a tensor.
pub fn bev_tensor(bev: &[u8]) -> rerun::Tensor {
    let data = rerun::TensorData::new(
        vec![2, BEV_CELLS as u64, BEV_CELLS as u64],
        rerun::TensorBuffer::U8(bev.to_vec().into()),
    );
    rerun::Tensor::new(data).with_dim_names(["channel (below, above)", "row (front)", "col (left)"])
}

/// The BEV grid as a colour image: red where points are above the split, green at ground
/// level, brighter with more points; the ego's cell white.
pub fn bev_image(bev: &[u8]) -> rerun::Image {
    let n = BEV_CELLS * BEV_CELLS;
    let scale = |c: u8| (u32::from(c.min(BEV_MAX_COUNT)) * 255 / u32::from(BEV_MAX_COUNT)) as u8;
    let mut rgb = Vec::with_capacity(3 * n);
    for i in 0..n {
        rgb.extend_from_slice(&[scale(bev[n + i]), scale(bev[i]), 0]);
    }
    let centre = (BEV_CELLS / 2) * BEV_CELLS + BEV_CELLS / 2;
    rgb[3 * centre..3 * centre + 3].copy_from_slice(&[255, 255, 255]);
    rerun::Image::from_rgb24(rgb, [BEV_CELLS as u32, BEV_CELLS as u32])
}

/// An ego-frame point (x forward, y left) in BEV image pixels (column, row).
pub fn bev_pixel(p: [f32; 2]) -> [f32; 2] {
    [
        (BEV_HALF_EXTENT_M as f32 - p[1]) / BEV_CELL_M,
        (BEV_HALF_EXTENT_M as f32 - p[0]) / BEV_CELL_M,
    ]
}

/// The CARLA classes with their names and palette for segmentation images.
pub fn semantic_classes() -> rerun::AnnotationContext {
    annotations(&SEMANTIC_CLASSES)
}

/// TransFuser++'s BEV classes with their names and colours.
pub fn bev_semantic_classes() -> rerun::AnnotationContext {
    annotations(&BEV_CLASSES)
}

fn annotations(classes: &[SemanticClass]) -> rerun::AnnotationContext {
    rerun::AnnotationContext::new(classes.iter().map(|c| {
        (
            u16::from(c.id),
            c.name,
            rerun::Rgba32::from_rgb(c.rgb[0], c.rgb[1], c.rgb[2]),
        )
    }))
}

pub const WAYPOINT_COLOR: rerun::Color = rerun::Color(rerun::Rgba32::from_rgb(255, 200, 0));
pub const TARGET_COLOR: rerun::Color = rerun::Color(rerun::Rgba32::from_rgb(255, 40, 200));
pub const PLAN_COLOR: rerun::Color = rerun::Color(rerun::Rgba32::from_rgb(0, 200, 255));
/// A learned policy's waypoints.
pub const POLICY_COLOR: rerun::Color = rerun::Color(rerun::Rgba32::from_rgb(120, 255, 80));

/// The RoadOption name of a command.
pub fn command_name(command: u32) -> &'static str {
    match command {
        1 => "left",
        2 => "right",
        3 => "straight",
        4 => "lane follow",
        5 => "change lane left",
        6 => "change lane right",
        _ => "void",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bev_pixels_put_the_ego_in_the_centre_and_the_front_at_the_top() {
        assert_eq!(bev_pixel([0.0, 0.0]), [128.0, 128.0]);
        assert_eq!(bev_pixel([32.0, 32.0]), [0.0, 0.0]);
        // 10 m ahead, 2 m to the right.
        assert_eq!(bev_pixel([10.0, -2.0]), [136.0, 88.0]);
    }
}
