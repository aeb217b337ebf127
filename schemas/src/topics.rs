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
pub const INFRACTIONS: &str = "/infractions";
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
