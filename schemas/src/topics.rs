//! Topic names, rates and frame ids of an episode file (docs/data-format.md lists them all):
//! the one home of these names, for the recorder that writes them and every reader of them.

pub const CAMERA_RGB: &str = "/camera/front/rgb";
pub const CAMERA_DEPTH: &str = "/camera/front/depth";
pub const CAMERA_SEMANTIC: &str = "/camera/front/semantic";
pub const CAMERA_CALIBRATION: &str = "/camera/front/calibration";
pub const CAMERA_AUG_RGB: &str = "/camera/augmented/rgb";
pub const CAMERA_AUG_DEPTH: &str = "/camera/augmented/depth";
pub const CAMERA_AUG_SEMANTIC: &str = "/camera/augmented/semantic";
pub const CAMERA_AUG_SHIFT: &str = "/camera/augmented/shift";
pub const BEV_SEMANTIC: &str = "/bev/semantic";
pub const BEV_SEMANTIC_AUG: &str = "/bev/semantic_augmented";
pub const LIDAR_POINTS: &str = "/lidar/points";
pub const LIDAR_BEV: &str = "/lidar/bev";
pub const TF: &str = "/tf";
pub const SCENE_ACTORS: &str = "/scene/actors";
pub const EGO_STATE: &str = "/ego/state";
pub const EGO_CONTROL: &str = "/ego/control";
pub const EXPERT_PLAN: &str = "/expert/plan";
/// What a learned policy answered (`mvcollect evaluate --policy --record`).
pub const POLICY_ACTION: &str = "/policy/action";
pub const ROUTE_TARGET: &str = "/route/target";
pub const VEHICLE_PHYSICS: &str = "/vehicle/physics";
pub const TRAFFIC_LIGHTS: &str = "/traffic_lights";
/// What a planner without sensors reads (the privileged observation), every step.
pub const PRIVILEGED: &str = "/privileged";
pub const INFRACTIONS: &str = "/infractions";
pub const SCENARIO_EVENTS: &str = "/scenario/events";
pub const EPISODE_SUMMARY: &str = "/episode/summary";

/// Frame ids of the transform tree world -> ego -> sensors.
pub const FRAME_WORLD: &str = "world";
pub const FRAME_EGO: &str = "ego";
pub const FRAME_LIDAR: &str = "lidar";
pub const FRAME_CAMERA: &str = "camera_front";
/// The augmented camera's optical frame (its pose changes every sensor frame).
pub const FRAME_CAMERA_AUG: &str = "camera_augmented";

/// Sensors are recorded every this many 20 Hz steps (4 Hz, as TransFuser++).
pub const SENSOR_EVERY_STEPS: u64 = 5;

/// The MCAP metadata record describing the episode.
pub const METADATA_EPISODE: &str = "mvdata.episode";

/// Every topic of an episode file, for readers that match on them (the constants above are
/// their names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Topic {
    CameraRgb,
    CameraDepth,
    CameraSemantic,
    CameraCalibration,
    CameraAugRgb,
    CameraAugDepth,
    CameraAugSemantic,
    CameraAugShift,
    BevSemantic,
    BevSemanticAug,
    LidarPoints,
    LidarBev,
    Tf,
    SceneActors,
    EgoState,
    EgoControl,
    ExpertPlan,
    PolicyAction,
    RouteTarget,
    VehiclePhysics,
    TrafficLights,
    Privileged,
    Infractions,
    ScenarioEvents,
    EpisodeSummary,
}

impl Topic {
    pub const ALL: [Topic; 25] = [
        Topic::CameraRgb,
        Topic::CameraDepth,
        Topic::CameraSemantic,
        Topic::CameraCalibration,
        Topic::CameraAugRgb,
        Topic::CameraAugDepth,
        Topic::CameraAugSemantic,
        Topic::CameraAugShift,
        Topic::BevSemantic,
        Topic::BevSemanticAug,
        Topic::LidarPoints,
        Topic::LidarBev,
        Topic::Tf,
        Topic::SceneActors,
        Topic::EgoState,
        Topic::EgoControl,
        Topic::ExpertPlan,
        Topic::PolicyAction,
        Topic::RouteTarget,
        Topic::VehiclePhysics,
        Topic::TrafficLights,
        Topic::Privileged,
        Topic::Infractions,
        Topic::ScenarioEvents,
        Topic::EpisodeSummary,
    ];

    /// The topic's name in the file.
    pub fn as_str(self) -> &'static str {
        match self {
            Topic::CameraRgb => CAMERA_RGB,
            Topic::CameraDepth => CAMERA_DEPTH,
            Topic::CameraSemantic => CAMERA_SEMANTIC,
            Topic::CameraCalibration => CAMERA_CALIBRATION,
            Topic::CameraAugRgb => CAMERA_AUG_RGB,
            Topic::CameraAugDepth => CAMERA_AUG_DEPTH,
            Topic::CameraAugSemantic => CAMERA_AUG_SEMANTIC,
            Topic::CameraAugShift => CAMERA_AUG_SHIFT,
            Topic::BevSemantic => BEV_SEMANTIC,
            Topic::BevSemanticAug => BEV_SEMANTIC_AUG,
            Topic::LidarPoints => LIDAR_POINTS,
            Topic::LidarBev => LIDAR_BEV,
            Topic::Tf => TF,
            Topic::SceneActors => SCENE_ACTORS,
            Topic::EgoState => EGO_STATE,
            Topic::EgoControl => EGO_CONTROL,
            Topic::ExpertPlan => EXPERT_PLAN,
            Topic::PolicyAction => POLICY_ACTION,
            Topic::RouteTarget => ROUTE_TARGET,
            Topic::VehiclePhysics => VEHICLE_PHYSICS,
            Topic::TrafficLights => TRAFFIC_LIGHTS,
            Topic::Privileged => PRIVILEGED,
            Topic::Infractions => INFRACTIONS,
            Topic::ScenarioEvents => SCENARIO_EVENTS,
            Topic::EpisodeSummary => EPISODE_SUMMARY,
        }
    }

    /// The topic of a name (None for a topic this format does not define).
    pub fn from_name(name: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.as_str() == name)
    }
}

impl std::fmt::Display for Topic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_topic_has_its_own_name_and_is_found_by_it() {
        let names: std::collections::BTreeSet<&str> =
            Topic::ALL.iter().map(|t| t.as_str()).collect();
        assert_eq!(names.len(), Topic::ALL.len());
        for topic in Topic::ALL {
            assert_eq!(Topic::from_name(topic.as_str()), Some(topic));
        }
        assert_eq!(Topic::from_name("/camera/rear/rgb"), None);
    }
}
