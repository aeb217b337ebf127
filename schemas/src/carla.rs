//! CARLA 0.9.12 sensor conventions shared by the recorder and the exports: the semantic classes
//! with their palette, and the 8-bit depth encodings.

/// A CARLA semantic class: its id in the semantic camera, its name and its palette colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SemanticClass {
    pub id: u8,
    pub name: &'static str,
    pub rgb: [u8; 3],
}

const fn semantic(id: u8, name: &'static str, rgb: [u8; 3]) -> SemanticClass {
    SemanticClass { id, name, rgb }
}

/// CARLA 0.9.12 semantic class ids (the rows of [`SEMANTIC_CLASSES`]).
pub mod class {
    pub const UNLABELED: u8 = 0;
    pub const BUILDING: u8 = 1;
    pub const FENCE: u8 = 2;
    pub const OTHER: u8 = 3;
    pub const PEDESTRIAN: u8 = 4;
    pub const POLE: u8 = 5;
    pub const ROAD_LINE: u8 = 6;
    pub const ROAD: u8 = 7;
    pub const SIDEWALK: u8 = 8;
    pub const VEGETATION: u8 = 9;
    pub const VEHICLE: u8 = 10;
    pub const WALL: u8 = 11;
    pub const TRAFFIC_SIGN: u8 = 12;
    pub const SKY: u8 = 13;
    pub const GROUND: u8 = 14;
    pub const BRIDGE: u8 = 15;
    pub const RAIL_TRACK: u8 = 16;
    pub const GUARD_RAIL: u8 = 17;
    pub const TRAFFIC_LIGHT: u8 = 18;
    pub const STATIC: u8 = 19;
    pub const DYNAMIC: u8 = 20;
    pub const WATER: u8 = 21;
    pub const TERRAIN: u8 = 22;
}

/// Every class of CARLA 0.9.12 (the CityScapes palette), indexed by id.
pub const SEMANTIC_CLASSES: [SemanticClass; 23] = [
    semantic(class::UNLABELED, "Unlabeled", [0, 0, 0]),
    semantic(class::BUILDING, "Building", [70, 70, 70]),
    semantic(class::FENCE, "Fence", [100, 40, 40]),
    semantic(class::OTHER, "Other", [55, 90, 80]),
    semantic(class::PEDESTRIAN, "Pedestrian", [220, 20, 60]),
    semantic(class::POLE, "Pole", [153, 153, 153]),
    semantic(class::ROAD_LINE, "RoadLine", [157, 234, 50]),
    semantic(class::ROAD, "Road", [128, 64, 128]),
    semantic(class::SIDEWALK, "SideWalk", [244, 35, 232]),
    semantic(class::VEGETATION, "Vegetation", [107, 142, 35]),
    semantic(class::VEHICLE, "Vehicles", [0, 0, 142]),
    semantic(class::WALL, "Wall", [102, 102, 156]),
    semantic(class::TRAFFIC_SIGN, "TrafficSign", [220, 220, 0]),
    semantic(class::SKY, "Sky", [70, 130, 180]),
    semantic(class::GROUND, "Ground", [81, 0, 81]),
    semantic(class::BRIDGE, "Bridge", [150, 100, 100]),
    semantic(class::RAIL_TRACK, "RailTrack", [230, 150, 140]),
    semantic(class::GUARD_RAIL, "GuardRail", [180, 165, 180]),
    semantic(class::TRAFFIC_LIGHT, "TrafficLight", [250, 170, 30]),
    semantic(class::STATIC, "Static", [110, 190, 160]),
    semantic(class::DYNAMIC, "Dynamic", [170, 120, 50]),
    semantic(class::WATER, "Water", [45, 60, 150]),
    semantic(class::TERRAIN, "Terrain", [145, 170, 100]),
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
    semantic(bev_class::UNLABELED, "unlabeled", [0, 0, 0]),
    semantic(bev_class::ROAD, "road", [200, 200, 200]),
    semantic(bev_class::SIDEWALK, "sidewalk", [255, 255, 255]),
    semantic(bev_class::LANE_MARKING, "lane marking", [255, 255, 0]),
    semantic(
        bev_class::LANE_MARKING_BROKEN,
        "broken lane marking",
        [50, 234, 157],
    ),
    semantic(bev_class::STOP_SIGN, "stop sign", [160, 160, 0]),
    semantic(bev_class::LIGHT_GREEN, "green light", [0, 255, 0]),
    semantic(bev_class::LIGHT_YELLOW, "yellow light", [255, 200, 0]),
    semantic(bev_class::LIGHT_RED, "red light", [255, 0, 0]),
    semantic(bev_class::VEHICLE, "vehicle", [250, 170, 30]),
    semantic(bev_class::WALKER, "walker", [220, 20, 60]),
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
