//! CARLA 0.9.12 sensor conventions shared by the recorder and the exports: the semantic classes
//! with their palette, and the 8-bit depth encodings.

/// A CARLA semantic class: its id in the semantic camera, its name and its palette colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SemanticClass {
    pub id: u8,
    pub name: &'static str,
    pub rgb: [u8; 3],
}

const fn class(id: u8, name: &'static str, rgb: [u8; 3]) -> SemanticClass {
    SemanticClass { id, name, rgb }
}

/// Every class of CARLA 0.9.12 (the CityScapes palette), indexed by id.
pub const SEMANTIC_CLASSES: [SemanticClass; 23] = [
    class(0, "Unlabeled", [0, 0, 0]),
    class(1, "Building", [70, 70, 70]),
    class(2, "Fence", [100, 40, 40]),
    class(3, "Other", [55, 90, 80]),
    class(4, "Pedestrian", [220, 20, 60]),
    class(5, "Pole", [153, 153, 153]),
    class(6, "RoadLine", [157, 234, 50]),
    class(7, "Road", [128, 64, 128]),
    class(8, "SideWalk", [244, 35, 232]),
    class(9, "Vegetation", [107, 142, 35]),
    class(10, "Vehicles", [0, 0, 142]),
    class(11, "Wall", [102, 102, 156]),
    class(12, "TrafficSign", [220, 220, 0]),
    class(13, "Sky", [70, 130, 180]),
    class(14, "Ground", [81, 0, 81]),
    class(15, "Bridge", [150, 100, 100]),
    class(16, "RailTrack", [230, 150, 140]),
    class(17, "GuardRail", [180, 165, 180]),
    class(18, "TrafficLight", [250, 170, 30]),
    class(19, "Static", [110, 190, 160]),
    class(20, "Dynamic", [170, 120, 50]),
    class(21, "Water", [45, 60, 150]),
    class(22, "Terrain", [145, 170, 100]),
];

/// The palette colour of a class id (black for unknown ids).
pub fn class_rgb(id: u8) -> [u8; 3] {
    SEMANTIC_CLASSES
        .get(usize::from(id))
        .map_or([0, 0, 0], |c| c.rgb)
}

/// carla_garage's BEV semantic classes (`config.bev_converter`; its ChauffeurNet-style renderer).
pub mod bev_class {
    pub const UNLABELED: u8 = 0;
    pub const ROAD: u8 = 1;
    pub const SIDEWALK: u8 = 2;
    pub const LANE_MARKING: u8 = 3;
    pub const LANE_MARKING_BROKEN: u8 = 4;
    pub const STOP_SIGN: u8 = 5;
    pub const LIGHT_GREEN: u8 = 6;
    pub const LIGHT_YELLOW: u8 = 7;
    pub const LIGHT_RED: u8 = 8;
    pub const VEHICLE: u8 = 9;
    pub const WALKER: u8 = 10;
}

/// The BEV classes in id order, with display colours (ours, for viewers).
pub const BEV_CLASSES: [SemanticClass; 11] = [
    class(bev_class::UNLABELED, "unlabeled", [0, 0, 0]),
    class(bev_class::ROAD, "road", [200, 200, 200]),
    class(bev_class::SIDEWALK, "sidewalk", [255, 255, 255]),
    class(bev_class::LANE_MARKING, "lane marking", [255, 255, 0]),
    class(
        bev_class::LANE_MARKING_BROKEN,
        "broken lane marking",
        [50, 234, 157],
    ),
    class(bev_class::STOP_SIGN, "stop sign", [160, 160, 0]),
    class(bev_class::LIGHT_GREEN, "green light", [0, 255, 0]),
    class(bev_class::LIGHT_YELLOW, "yellow light", [255, 200, 0]),
    class(bev_class::LIGHT_RED, "red light", [255, 0, 0]),
    class(bev_class::VEHICLE, "vehicle", [250, 170, 30]),
    class(bev_class::WALKER, "walker", [220, 20, 60]),
];

/// Far plane of CARLA's depth camera, m: its encoding saturates there (our sky is at it).
pub const DEPTH_FAR_M: f32 = 1000.0;

/// CARLA's logarithmic depth in 8 bits (its `LogarithmicDepth` view):
/// 255 x (1 + ln(d / 1000) / 5.70378), clipped.
pub fn depth_log_u8(depth_m: f32) -> u8 {
    let normalized = (depth_m / DEPTH_FAR_M).max(1e-6);
    ((1.0 + normalized.ln() / 5.70378).clamp(0.0, 1.0) * 255.0).round() as u8
}

/// The 8-bit depth TransFuser++ saves: CARLA's normalised depth d / 1000 (its 24-bit encoding
/// read back by `convert_depth`) times 255, rounded; 1 level is 3.92 m.
pub fn depth_linear_u8(depth_m: f32) -> u8 {
    ((depth_m / DEPTH_FAR_M).clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_are_indexed_by_id() {
        for (i, c) in SEMANTIC_CLASSES.iter().enumerate() {
            assert_eq!(usize::from(c.id), i);
        }
        for (i, c) in BEV_CLASSES.iter().enumerate() {
            assert_eq!(usize::from(c.id), i);
        }
        assert_eq!(class_rgb(7), [128, 64, 128]);
        assert_eq!(class_rgb(18), [250, 170, 30]);
        assert_eq!(class_rgb(200), [0, 0, 0]);
    }

    #[test]
    fn depth_encodings() {
        assert_eq!(depth_log_u8(1000.0), 255);
        assert_eq!(depth_log_u8(0.0), 0);
        assert_eq!(depth_linear_u8(1000.0), 255);
        assert_eq!(depth_linear_u8(0.0), 0);
        // 10 m is 2.55 levels: rounds to 3.
        assert_eq!(depth_linear_u8(10.0), 3);
        assert_eq!(depth_linear_u8(5000.0), 255);
    }
}
